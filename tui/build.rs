//! Build script: the commit `obdkit --version` prints. `OBDKIT_GIT_COMMIT` if set (for
//! builds from a source archive), else `git rev-parse --short HEAD` in the source tree,
//! else "unknown" (no git, or not a checkout).

use std::path::PathBuf;
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .args(args)
        .current_dir(std::env::var_os("CARGO_MANIFEST_DIR")?)
        .output()
        .ok()?;
    let text = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (out.status.success() && !text.is_empty()).then_some(text)
}

fn main() {
    println!("cargo:rerun-if-env-changed=OBDKIT_GIT_COMMIT");
    let commit = std::env::var("OBDKIT_GIT_COMMIT")
        .ok()
        .filter(|c| !c.is_empty())
        .or_else(|| git(&["rev-parse", "--short", "HEAD"]));
    if commit.is_some() {
        // Rebuild when HEAD moves: HEAD itself (a checkout) and the branch it points at
        // (a commit), or packed-refs where the branch lives after `git gc`.
        let mut watch = vec!["HEAD".to_string(), "packed-refs".to_string()];
        if let Some(r) = git(&["symbolic-ref", "-q", "HEAD"]) {
            watch.push(r);
        }
        for w in watch {
            if let Some(p) = git(&["rev-parse", "--git-path", &w]) {
                let p = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap()).join(p);
                if p.exists() {
                    println!("cargo:rerun-if-changed={}", p.display());
                }
            }
        }
    }
    println!(
        "cargo:rustc-env=OBDKIT_GIT_COMMIT={}",
        commit.as_deref().unwrap_or("unknown")
    );
}
