//! `hoverlab completions SHELL`: the shell completion script, generated from the command-line
//! definition by `clap_complete`, on standard output.

use anyhow::Result;
use clap_complete::Shell;

/// Arguments of `hoverlab completions`.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  hoverlab completions bash > ~/.local/share/bash-completion/completions/hoverlab
  hoverlab completions zsh > ~/.zfunc/_hoverlab")]
pub struct Args {
    /// The shell to complete for.
    #[arg(value_enum)]
    shell: Shell,
}

/// Print the completion script of `cmd` for the shell.
pub fn run(args: Args, mut cmd: clap::Command) -> Result<()> {
    let mut script = Vec::new();
    clap_complete::generate(args.shell, &mut cmd, "hoverlab", &mut script);
    crate::common::write_stdout(&String::from_utf8_lossy(&script))
}
