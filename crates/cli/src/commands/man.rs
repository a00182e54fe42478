//! `hoverlab man`: the man page (roff), generated from the command-line definition by
//! `clap_mangen`: `hoverlab(1)` on standard output, or with `--out DIR` one page per command
//! (`hoverlab.1`, `hoverlab-estimate.1`, …) written into DIR.

use crate::common::write_atomic;
use anyhow::{Context, Result};
use std::path::PathBuf;

/// Arguments of `hoverlab man`.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  hoverlab man | man -l -
  hoverlab man --out ~/.local/share/man/man1")]
pub struct Args {
    /// Write `hoverlab.1` and one page per command (`hoverlab-estimate.1`, …) into DIR.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

/// The roff page of one command.
fn render(cmd: clap::Command) -> Result<Vec<u8>> {
    let mut page = Vec::new();
    clap_mangen::Man::new(cmd)
        .render(&mut page)
        .context("cannot render the man page")?;
    Ok(page)
}

/// Print or write the man pages of `cmd`.
pub fn run(args: Args, cmd: clap::Command) -> Result<()> {
    let cmd = cmd.version(env!("CARGO_PKG_VERSION"));
    let Some(dir) = args.out else {
        return crate::common::write_stdout(&String::from_utf8_lossy(&render(cmd)?));
    };
    let mut written = vec![dir.join("hoverlab.1")];
    write_atomic(&written[0], &render(cmd.clone())?)?;
    for sub in cmd.get_subcommands().filter(|s| s.get_name() != "help") {
        let name = format!("hoverlab-{}", sub.get_name());
        let path = dir.join(format!("{name}.1"));
        write_atomic(
            &path,
            &render(sub.clone().name(name).version(env!("CARGO_PKG_VERSION")))?,
        )?;
        written.push(path);
    }
    for p in written {
        outln!("{}", p.display());
    }
    Ok(())
}
