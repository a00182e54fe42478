//! The README is tested: every command of its ```sh blocks runs here, against the repository's
//! own test data, and the output shown under a command is compared with what it prints.
//!
//! The rules (also in the README's "How the README is tested"):
//! - a ```sh block: one command per line (`\` continues a line, `#` starts a comment); each runs in
//!   a scratch folder in which `crates`, `docs`, `tools` and `python` are the repository's (so
//!   nothing is written into the checkout), must exit 0, and `hoverlab` / `cargo run … -p hoverlab
//!   --` is the binary under test. Other `cargo` commands run with the repository's manifest.
//! - a command whose comment says `not run: REASON` is skipped, its reason printed; few are allowed
//!   ([`MAX_NOT_RUN`]), each with a reason.
//! - a ```text block right after a ```sh block is the output of that block's last command: its
//!   lines must appear in that order in the output (stderr, then stdout; other lines may lie
//!   between; runs of spaces count as one; `…` stands for any one word, or for the rest of the
//!   line at its end). Numbers are compared as numbers: an integer exactly, a decimal to one unit
//!   of its last digit. In a ```text timing block (timings of this machine) every number may lie
//!   within a factor of [`TIMING_FACTOR`]. An output whose first line starts with `error:` expects
//!   the command to fail.
//! - any other ```text block whose lines start with `hoverlab ` is a usage synopsis: each
//!   command must exist and each `--option` it names must be one that command's `--help` lists.
//!
//! The comparison is this file's own (a tolerance per number), not trycmd's exact text match with
//! wildcards, because the README's figures are printed by deterministic but floating-point code
//! and by timings.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Commands marked `not run:` allowed in the README.
const MAX_NOT_RUN: usize = 10;
/// A timing may be this many times faster or slower than the README says.
const TIMING_FACTOR: f64 = 8.0;

/// One fenced block of the README.
#[derive(Debug, Clone)]
struct Block {
    info: String,
    line: usize,
    body: Vec<String>,
}

fn blocks(md: &str) -> Vec<Block> {
    let mut out = Vec::new();
    let mut open: Option<Block> = None;
    for (i, raw) in md.lines().enumerate() {
        let t = raw.trim_start();
        if let Some(info) = t.strip_prefix("```") {
            match open.take() {
                None => {
                    open = Some(Block {
                        info: info.trim().to_string(),
                        line: i + 1,
                        body: Vec::new(),
                    })
                }
                Some(b) => out.push(b),
            }
        } else if let Some(b) = open.as_mut() {
            b.body.push(raw.to_string());
        }
    }
    out
}

/// One command of a ```sh block, with its README line and its comment.
#[derive(Debug, Clone)]
struct Cmd {
    line: usize,
    words: Vec<String>,
    comment: String,
}

fn commands(b: &Block) -> Vec<Cmd> {
    let mut out = Vec::new();
    let mut pending = String::new();
    let mut start = 0;
    for (k, raw) in b.body.iter().enumerate() {
        let line = raw.trim();
        if pending.is_empty() {
            start = b.line + 1 + k;
        }
        if let Some(cont) = line.strip_suffix('\\') {
            pending.push_str(cont);
            pending.push(' ');
            continue;
        }
        pending.push_str(line);
        let full = std::mem::take(&mut pending);
        let (code, comment) = split_comment(&full);
        if code.trim().is_empty() {
            continue;
        }
        let words = shlex::split(code).unwrap_or_else(|| panic!("README line {start}: cannot split {code:?}"));
        out.push(Cmd {
            line: start,
            words,
            comment: comment.trim().to_string(),
        });
    }
    out
}

/// Split at the first `#` that starts a word outside quotes.
fn split_comment(s: &str) -> (&str, &str) {
    let (mut single, mut double, mut prev_space) = (false, false, true);
    for (i, c) in s.char_indices() {
        match c {
            '\'' if !double => single = !single,
            '"' if !single => double = !double,
            '#' if !single && !double && prev_space => return (&s[..i], &s[i + 1..]),
            _ => {}
        }
        prev_space = c.is_whitespace();
    }
    (s, "")
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

fn bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_hoverlab"))
}

/// A scratch folder that sees the repository's data but keeps every output.
fn scratch() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for name in ["crates", "docs", "tools", "python"] {
        std::os::unix::fs::symlink(repo().join(name), dir.path().join(name)).unwrap();
    }
    dir
}

/// The process a README command stands for.
fn process(words: &[String], cwd: &Path) -> Command {
    let w: Vec<&str> = words.iter().map(String::as_str).collect();
    let mut cmd;
    if w[0] == "hoverlab" {
        cmd = Command::new(bin());
        cmd.args(&w[1..]);
    } else if w[0] == "cargo" && w.len() > 1 && w[1] == "run" && w.windows(2).any(|p| p == ["-p", "hoverlab"]) {
        let rest = w.iter().position(|x| *x == "--").map_or(&w[w.len()..], |k| &w[k + 1..]);
        cmd = Command::new(bin());
        cmd.args(rest);
    } else if w[0] == "cargo" {
        // the repository's workspace and target folder, this scratch folder as the working one
        cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
        cmd.arg(w[1])
            .arg("--manifest-path")
            .arg(repo().join("Cargo.toml"))
            .args(&w[2..]);
        let target = bin().parent().and_then(Path::parent).unwrap().to_path_buf();
        cmd.env("CARGO_TARGET_DIR", target);
    } else {
        cmd = Command::new(w[0]);
        cmd.args(&w[1..]);
    }
    cmd.current_dir(cwd);
    cmd
}

/// Words of a line with runs of spaces made one.
fn words(s: &str) -> Vec<&str> {
    s.split_whitespace().collect()
}

/// Split a word into text and numbers: `"1.77°,"` → [Text(""), Num("1.77"), Text("°,")].
fn pieces(w: &str) -> Vec<(bool, String)> {
    let mut out: Vec<(bool, String)> = Vec::new();
    let cs: Vec<char> = w.chars().collect();
    let mut i = 0;
    while i < cs.len() {
        let starts_num = cs[i].is_ascii_digit()
            || (cs[i] == '-'
                && i + 1 < cs.len()
                && cs[i + 1].is_ascii_digit()
                && (i == 0 || !cs[i - 1].is_alphanumeric()));
        if starts_num {
            let mut j = i + 1;
            while j < cs.len()
                && (cs[j].is_ascii_digit() || (cs[j] == '.' && j + 1 < cs.len() && cs[j + 1].is_ascii_digit()))
            {
                j += 1;
            }
            out.push((true, cs[i..j].iter().collect()));
            i = j;
        } else {
            let mut j = i + 1;
            while j < cs.len() && !(cs[j].is_ascii_digit() || cs[j] == '-') {
                j += 1;
            }
            match out.last_mut() {
                Some((false, t)) => t.push_str(&cs[i..j].iter().collect::<String>()),
                _ => out.push((false, cs[i..j].iter().collect())),
            }
            i = j;
        }
    }
    out
}

fn number_matches(want: &str, got: &str, timing: bool) -> bool {
    let (Ok(w), Ok(g)) = (want.parse::<f64>(), got.parse::<f64>()) else {
        return false;
    };
    if timing {
        return (w == 0.0 && g == 0.0) || (w * g > 0.0 && (g / w).abs().max((w / g).abs()) <= TIMING_FACTOR);
    }
    let decimals = want.split_once('.').map_or(0, |(_, d)| d.len());
    if decimals == 0 {
        return w == g;
    }
    (w - g).abs() <= 10f64.powi(-(decimals as i32)) * 1.000_001
}

fn word_matches(want: &str, got: &str, timing: bool) -> bool {
    let (a, b) = (pieces(want), pieces(got));
    a.len() == b.len()
        && a.iter()
            .zip(&b)
            .all(|((na, ta), (nb, tb))| na == nb && if *na { number_matches(ta, tb, timing) } else { ta == tb })
}

fn line_matches(want: &str, got: &str, timing: bool) -> bool {
    let (w, g) = (words(want), words(got));
    for (k, ww) in w.iter().enumerate() {
        if *ww == "…" && k + 1 == w.len() {
            return g.len() >= k;
        }
        match g.get(k) {
            None => return false,
            Some(gw) if *ww == "…" || word_matches(ww, gw, timing) => {}
            Some(_) => return false,
        }
    }
    w.len() == g.len()
}

/// Where the expected lines were not found in order, the first that is missing.
fn compare(expected: &[String], actual: &str, timing: bool) -> Result<(), String> {
    let lines: Vec<&str> = actual.lines().collect();
    let mut at = 0;
    for want in expected.iter().filter(|l| !l.trim().is_empty()) {
        match (at..lines.len()).find(|&k| line_matches(want, lines[k], timing)) {
            Some(k) => at = k + 1,
            None => return Err(format!("expected line not found (in order): {want:?}")),
        }
    }
    Ok(())
}

/// What a README run found wrong, one entry per failure.
fn run_readme(md: &str) -> (Vec<String>, Vec<String>) {
    let all = blocks(md);
    let (mut failures, mut skipped) = (Vec::new(), Vec::new());
    let dir = scratch();
    let mut ran = 0;
    for (i, b) in all.iter().enumerate() {
        if b.info != "sh" {
            if b.info == "text" && !(i > 0 && all[i - 1].info == "sh" && follows(md, &all[i - 1], b)) {
                check_usage(b, &mut failures);
            }
            continue;
        }
        let expected = all
            .get(i + 1)
            .filter(|n| n.info.starts_with("text") && follows(md, b, n))
            .cloned();
        let cmds = commands(b);
        for (k, c) in cmds.iter().enumerate() {
            if let Some(reason) = c.comment.split_once("not run:").map(|(_, r)| r.trim()) {
                if reason.len() < 10 {
                    failures.push(format!("README line {}: `not run:` needs a reason", c.line));
                }
                skipped.push(format!(
                    "README line {}: {} — not run: {reason}",
                    c.line,
                    c.words.join(" ")
                ));
                continue;
            }
            ran += 1;
            // `CMD > FILE`: stdout into FILE (in the scratch folder)
            let (words, into) = match c.words.iter().position(|w| w == ">") {
                Some(k) if k + 2 == c.words.len() => (&c.words[..k], Some(dir.path().join(&c.words[k + 1]))),
                _ => (&c.words[..], None),
            };
            let out = process(words, dir.path()).output();
            let Ok(out) = out else {
                failures.push(format!("README line {}: cannot start {:?}", c.line, c.words[0]));
                continue;
            };
            if let Some(path) = &into {
                std::fs::write(path, &out.stdout).unwrap();
            }
            let text = format!(
                "{}{}",
                String::from_utf8_lossy(&out.stderr),
                if into.is_some() {
                    String::new()
                } else {
                    String::from_utf8_lossy(&out.stdout).into_owned()
                }
            );
            let last = k + 1 == cmds.len();
            let exp = expected.as_ref().filter(|_| last);
            let wants_error = exp.is_some_and(|e| {
                e.body
                    .iter()
                    .find(|l| !l.trim().is_empty())
                    .is_some_and(|l| l.starts_with("error:"))
            });
            if out.status.success() == wants_error {
                failures.push(format!(
                    "README line {}: `{}` {} (exit {:?})\n{}",
                    c.line,
                    c.words.join(" "),
                    if wants_error { "should fail" } else { "failed" },
                    out.status.code(),
                    tail(&text)
                ));
                continue;
            }
            if let Some(e) = exp
                && let Err(why) = compare(&e.body, &text, e.info.contains("timing"))
            {
                failures.push(format!(
                    "README line {}: `{}`: {why}\n--- its output:\n{}",
                    c.line,
                    c.words.join(" "),
                    tail(&text)
                ));
            }
        }
    }
    if ran == 0 {
        failures.push("no README command ran".into());
    }
    (failures, skipped)
}

fn tail(s: &str) -> String {
    let lines: Vec<&str> = s.lines().collect();
    lines[lines.len().saturating_sub(40)..].join("\n")
}

/// `b` starts right after `a` ends (only blank lines between).
fn follows(md: &str, a: &Block, b: &Block) -> bool {
    let end = a.line + a.body.len() + 1; // the closing fence, 1-based
    md.lines()
        .skip(end)
        .take(b.line.saturating_sub(end + 1))
        .all(|l| l.trim().is_empty())
}

/// A usage synopsis: the command exists and lists every option it names.
fn check_usage(b: &Block, failures: &mut Vec<String>) {
    let mut help_of = std::collections::BTreeMap::<String, String>::new();
    for (k, raw) in b.body.iter().enumerate() {
        let line = raw.trim();
        let Some(rest) = line.strip_prefix("hoverlab ") else {
            if !line.is_empty() && !line.starts_with('[') && !line.starts_with('-') && k == 0 {
                return; // not a synopsis
            }
            continue;
        };
        let mut path: Vec<&str> = Vec::new();
        for w in rest.split_whitespace() {
            if w.chars().all(|c| c.is_ascii_lowercase() || c == '-') && !w.starts_with('-') {
                path.push(w);
            } else {
                break;
            }
            if path.len() == 2 || (path.len() == 1 && path[0] != "identify") {
                break;
            }
        }
        let key = path.join(" ");
        let help = help_of.entry(key.clone()).or_insert_with(|| {
            let out = Command::new(bin()).args(&path).arg("--help").output().unwrap();
            if !out.status.success() {
                failures.push(format!(
                    "README line {}: `hoverlab {key}` is not a command",
                    b.line + 1 + k
                ));
            }
            String::from_utf8_lossy(&out.stdout).into_owned()
        });
        for opt in rest
            .split(|c: char| !(c.is_ascii_alphanumeric() || c == '-'))
            .filter(|w| w.starts_with("--") && w.len() > 2)
        {
            let listed = help.contains(&format!("{opt} "))
                || help.contains(&format!("{opt}\n"))
                || help.contains(&format!("{opt},"));
            if !listed {
                failures.push(format!(
                    "README line {}: `hoverlab {key}` has no option {opt}",
                    b.line + 1 + k
                ));
            }
        }
    }
}

#[test]
fn every_readme_command_runs_and_prints_what_the_readme_shows() {
    let md = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let (failures, skipped) = run_readme(&md);
    for s in &skipped {
        println!("{s}");
    }
    assert!(
        skipped.len() <= MAX_NOT_RUN,
        "{} README commands are marked not run (at most {MAX_NOT_RUN})",
        skipped.len()
    );
    assert!(
        failures.is_empty(),
        "{} README failure(s):\n\n{}",
        failures.len(),
        failures.join("\n\n")
    );
}

/// The harness itself: a drifted number, a broken command and an unknown option are caught.
#[test]
fn the_harness_catches_a_drifted_number_a_broken_command_and_a_wrong_option() {
    let f = "crates/flight/tests/data/synthetic_imu_100hz.csv";
    let good = format!(
        "```sh\nhoverlab estimate {f} --skip-s 5 --filter mekf\n```\n\n```text\n  mekf 0.35 0.29 0.20 | …\n```\n"
    );
    assert_eq!(run_readme(&good).0, Vec::<String>::new());
    let drifted = good.replace("0.35", "0.37");
    assert!(
        run_readme(&drifted)
            .0
            .iter()
            .any(|e| e.contains("expected line not found"))
    );
    let broken = good.replace("--skip-s 5", "--skip-seconds 5");
    assert!(run_readme(&broken).0.iter().any(|e| e.contains("failed")));
    let usage = "```text\nhoverlab estimate FILE [--frobnicate]\n```\n```sh\nhoverlab vehicle\n```\n";
    assert!(run_readme(usage).0.iter().any(|e| e.contains("no option --frobnicate")));
    // timings: a factor inside TIMING_FACTOR passes, beyond fails
    assert!(compare(&["loop 2700× real time".into()], "loop 900× real time", true).is_ok());
    assert!(compare(&["loop 2700× real time".into()], "loop 90× real time", true).is_err());
    assert!(compare(&["a 1.25 b".into()], "a 1.26 b", false).is_ok());
    assert!(compare(&["a 1.25 b".into()], "a 1.27 b", false).is_err());
    assert!(compare(&["n 6000".into()], "n 6001", false).is_err());
}
