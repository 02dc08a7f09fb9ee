//! Records the git commit and dirty flag of the source tree for provenance.json.
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let commit = git(&["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into());
    let dirty = git(&["status", "--porcelain", "--untracked-files=no"])
        .map(|s| (!s.is_empty()).to_string())
        .unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=BALLAST_GIT_COMMIT={commit}");
    println!("cargo:rustc-env=BALLAST_GIT_DIRTY={dirty}");
    println!("cargo:rerun-if-changed=.git/HEAD");
    println!("cargo:rerun-if-changed=.git/index");
    println!("cargo:rerun-if-changed=.git/refs/heads");
    // The dirty flag must follow edits that are not staged too: a binary rebuilt from an
    // edited tree once claimed the clean commit it started from.
    for path in ["src", "Cargo.toml", "Cargo.lock", "studies", "build.rs"] {
        println!("cargo:rerun-if-changed={path}");
    }
}
