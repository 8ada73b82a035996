//! Records the git commit the binary is built from (column
//! `runs.git_commit`), with `+dirty` when the code that compiles (src,
//! build.rs, Cargo.toml, Cargo.lock) differs from it; "unknown" when git or
//! the checkout is unavailable (e.g. a source tarball).

use std::process::Command;

/// Runs git with `args`, returning its trimmed stdout on success.
fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    if !out.status.success() {
        return None;
    }
    let s = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (!s.is_empty()).then_some(s)
}

fn main() {
    let mut commit = git(&["rev-parse", "--short=12", "HEAD"]).unwrap_or_else(|| "unknown".into());
    // `--no-optional-locks`: status must not refresh and rewrite the index,
    // which would make the next cargo command rerun this script and
    // rebuild the crate for nothing.
    let changed = git(&[
        "--no-optional-locks",
        "status",
        "--porcelain",
        "--untracked-files=no",
        "--",
        "src",
        "build.rs",
        "Cargo.toml",
        "Cargo.lock",
    ]);
    if commit != "unknown" && changed.is_some() {
        commit.push_str("+dirty");
    }
    println!("cargo:rustc-env=UAVCJ_GIT_COMMIT={commit}");
    // Rebuild when HEAD moves: HEAD itself (checkout), the branch ref it
    // points to (commit) and packed refs. Worktrees keep these outside
    // `.git`, so ask git where they live. The index is not watched: the
    // dirty state changes only with the code (watched below) or HEAD.
    let mut watched = vec!["HEAD".to_string(), "packed-refs".to_string()];
    if let Some(branch) = git(&["symbolic-ref", "-q", "HEAD"]) {
        watched.push(branch);
    }
    for name in watched {
        // A missing file would make cargo rerun this script every build.
        if let Some(path) =
            git(&["rev-parse", "--git-path", &name]).filter(|p| std::path::Path::new(p).exists())
        {
            println!("cargo:rerun-if-changed={path}");
        }
    }
    // The code itself (a directory is watched recursively): an edit makes
    // the tree dirty without touching git's files.
    for path in ["build.rs", "src", "Cargo.toml", "Cargo.lock"] {
        println!("cargo:rerun-if-changed={path}");
    }
}
