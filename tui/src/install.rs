//! What installing obdkit as a command-line tool needs besides the binary: the version line
//! with the commit it was built from, shell completions (`obdkit completions SHELL`) and the
//! manual page (`obdkit manpage`), both generated from the command line's own definition.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use clap::{Args, CommandFactory, ValueEnum};

use crate::cli::Cli;

/// The commit the binary was built from (`git rev-parse --short HEAD` at build time), or
/// `unknown` when it was built outside a git checkout.
pub const COMMIT: &str = env!("OBDKIT_GIT_COMMIT");

/// What `obdkit --version` prints after the name: `0.1.0 (commit 1a2b3c4)`.
pub const VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (commit ",
    env!("OBDKIT_GIT_COMMIT"),
    ")"
);

/// A shell `obdkit completions` writes for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Shell {
    /// Bash: `source <(obdkit completions bash)`, or save it in
    /// `~/.local/share/bash-completion/completions/obdkit`
    Bash,
    /// Zsh: save it as `_obdkit` in a directory of `$fpath`
    Zsh,
    /// Fish: save it as `~/.config/fish/completions/obdkit.fish`
    Fish,
    /// PowerShell: `obdkit completions powershell | Out-String | Invoke-Expression` in `$PROFILE`
    Powershell,
    /// Elvish
    Elvish,
}

impl From<Shell> for clap_complete::Shell {
    fn from(s: Shell) -> Self {
        match s {
            Shell::Bash => clap_complete::Shell::Bash,
            Shell::Zsh => clap_complete::Shell::Zsh,
            Shell::Fish => clap_complete::Shell::Fish,
            Shell::Powershell => clap_complete::Shell::PowerShell,
            Shell::Elvish => clap_complete::Shell::Elvish,
        }
    }
}

/// `obdkit completions`.
#[derive(Debug, Args)]
pub struct CompletionsArgs {
    /// The shell: bash, zsh, fish, powershell or elvish
    #[arg(value_enum)]
    pub shell: Shell,
}

/// `obdkit manpage`.
#[derive(Debug, Args)]
pub struct ManpageArgs {
    /// Write obdkit.1 and one page per subcommand (obdkit-scan.1, ...) into DIR instead of
    /// printing obdkit.1 on stdout
    #[arg(long, value_name = "DIR")]
    pub dir: Option<PathBuf>,
}

/// The completion script for `shell`.
pub fn completions(shell: Shell) -> Vec<u8> {
    let mut out = Vec::new();
    clap_complete::generate(
        clap_complete::Shell::from(shell),
        &mut Cli::command(),
        "obdkit",
        &mut out,
    );
    out
}

/// The manual page `obdkit(1)` in roff.
pub fn manpage() -> Vec<u8> {
    let mut out = Vec::new();
    // Rendering into memory cannot fail.
    let _ = clap_mangen::Man::new(Cli::command()).render(&mut out);
    out
}

/// Write `obdkit.1` and a page per subcommand into `dir` (made if missing); the files
/// written.
pub fn manpages_to(dir: &Path) -> io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let cmd = Cli::command();
    clap_mangen::generate_to(cmd.clone(), dir)?;
    let mut files = vec![dir.join("obdkit.1")];
    files.extend(
        cmd.get_subcommands()
            .filter(|s| !s.is_hide_set())
            .map(|s| dir.join(format!("obdkit-{}.1", s.get_name()))),
    );
    Ok(files)
}

/// Run `obdkit completions`: the script on `out`; `Err` if it could not be written.
pub fn run_completions(args: &CompletionsArgs, out: &mut dyn Write) -> io::Result<()> {
    out.write_all(&completions(args.shell))?;
    out.flush()
}

/// Run `obdkit manpage`: the page on `out`, or the pages into `--dir` (their paths on `out`).
pub fn run_manpage(args: &ManpageArgs, out: &mut dyn Write) -> io::Result<()> {
    match &args.dir {
        None => out.write_all(&manpage())?,
        Some(dir) => {
            for f in manpages_to(dir)? {
                writeln!(out, "{}", f.display())?;
            }
        }
    }
    out.flush()
}
