//! Every output path of a command, checked before the work starts: a run of minutes whose
//! report cannot be written, or whose two outputs overwrite each other, has failed before it
//! began (issue 28). An output is refused (exit 2, naming the option, the path and what was
//! expected) when its extension is not its format's, it is a folder, its folder is missing or
//! cannot be written, its name passes 255 bytes, or another output of the same command has the
//! same file. A device (`/dev/null`, `/dev/full`, a FIFO) is written in place; its write errors
//! come later, as the system's (exit 1), naming the file.

use super::InputError;
use anyhow::Result;
use emu_brake::shell::capture::LogFormat;
use std::path::{Path, PathBuf};

/// What an output holds, for its extension check.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Any extension: a CSV, a JUnit XML.
    File,
    /// A capture: .log, .asc or .blf.
    Capture,
    /// A figure: .png or .svg.
    Figure,
}

#[derive(Debug, Clone, Copy)]
pub struct Output<'a> {
    pub flag: &'static str,
    pub path: &'a Path,
    pub kind: Kind,
}

pub fn file<'a>(flag: &'static str, path: &'a Path) -> Output<'a> {
    Output {
        flag,
        path,
        kind: Kind::File,
    }
}
pub fn capture<'a>(flag: &'static str, path: &'a Path) -> Output<'a> {
    Output {
        flag,
        path,
        kind: Kind::Capture,
    }
}
pub fn figure<'a>(flag: &'static str, path: &'a Path) -> Output<'a> {
    Output {
        flag,
        path,
        kind: Kind::Figure,
    }
}

/// The longest file name a Linux file system takes.
const NAME_MAX: usize = 255;

/// Checks every output of one command, that no two share a file, and that none is one of the
/// command's inputs (`inputs`: (option, path)).
pub fn check_with_inputs(outs: &[Output], inputs: &[(&str, &Path)]) -> Result<()> {
    for (key, o) in identities(outs)? {
        if let Some((flag, p)) = inputs
            .iter()
            .find(|(_, p)| identity(p).as_ref() == Some(&key))
        {
            return Err(InputError(format!(
                "{} `{}` is the input {flag} `{}`: writing it would lose the input; expected another path",
                o.flag,
                o.path.display(),
                p.display()
            ))
            .into());
        }
    }
    Ok(())
}

/// What a path is, for telling two paths to one file apart: an existing file by its device and
/// inode (a link, `./a` and `a` alike), a new one by its resolved folder and name.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Identity {
    Existing(u64, u64),
    New(PathBuf),
}

fn identity(p: &Path) -> Option<Identity> {
    use std::os::unix::fs::MetadataExt;
    let m = std::fs::metadata(p).ok()?;
    Some(Identity::Existing(m.dev(), m.ino()))
}

/// Checks every output of one command, and that no two share a file.
pub fn check(outs: &[Output]) -> Result<()> {
    identities(outs).map(drop)
}

/// Each output checked, with its identity; an error for the first bad one, or a shared file.
fn identities<'o, 'p>(outs: &'o [Output<'p>]) -> Result<Vec<(Identity, &'o Output<'p>)>> {
    let mut seen: Vec<(Identity, &Output)> = Vec::with_capacity(outs.len());
    for o in outs {
        let key = check_one(o).map_err(|why| {
            InputError(format!(
                "{} `{}`: {why}",
                o.flag,
                o.path.display().to_string().escape_debug()
            ))
        })?;
        if identity(Path::new("/dev/null")).is_some_and(|n| n == key) {
            continue;
        }
        if let Some((_, first)) = seen.iter().find(|(k, _)| *k == key) {
            return Err(InputError(format!(
                "{} `{}` and {} `{}` are the same file; expected a path of its own for each output",
                first.flag,
                first.path.display(),
                o.flag,
                o.path.display()
            ))
            .into());
        }
        seen.push((key, o));
    }
    Ok(seen)
}

/// The output's identity, or why it cannot be written.
fn check_one(o: &Output) -> Result<Identity, String> {
    let meta = std::fs::metadata(o.path).ok();
    if meta.as_ref().is_some_and(|m| m.is_dir()) {
        return Err("is a folder; expected a file".into());
    }
    if meta.as_ref().is_some_and(|m| !m.is_file()) {
        // A device or a FIFO: written in place (shell::atomic), in its format's default.
        if o.kind == Kind::Capture && ext(o.path).eq_ignore_ascii_case("blf") {
            return Err(
                "a BLF capture writes its header last (it seeks back): expected a regular file, not a FIFO or a device".into(),
            );
        }
        return identity(o.path).ok_or_else(|| "cannot be opened".to_string());
    }
    check_kind(o)?;
    check_name(o.path)?;
    if let Some(id) = identity(o.path) {
        return Ok(id);
    }
    // A link to a file not yet there names that file: the one the output will write.
    let target = match std::fs::read_link(o.path) {
        Ok(t) => o.path.parent().unwrap_or(Path::new(".")).join(t),
        Err(_) => o.path.to_path_buf(),
    };
    let name = check_name(&target)?;
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let dir =
        std::fs::canonicalize(dir).map_err(|e| format!("its folder `{}`: {e}", dir.display()))?;
    if !dir.is_dir() {
        return Err(format!("`{}` is not a folder", dir.display()));
    }
    // Writable: what the output itself will do, a temporary file beside it, removed at once.
    tempfile::Builder::new()
        .prefix(".emu-brake-check.")
        .tempfile_in(&dir)
        .map_err(|e| format!("cannot write in its folder `{}`: {e}", dir.display()))?;
    Ok(Identity::New(dir.join(name)))
}

fn check_kind(o: &Output) -> Result<(), String> {
    match o.kind {
        Kind::File => Ok(()),
        Kind::Capture => LogFormat::from_path(o.path).map(|_| ()).map_err(|_| {
            format!(
                "the extension `{}` is not a capture format; expected .log (candump -L), .asc or .blf",
                ext(o.path)
            )
        }),
        Kind::Figure if matches!(ext(o.path).to_ascii_lowercase().as_str(), "png" | "svg") => Ok(()),
        Kind::Figure => Err(format!(
            "the extension `{}` is not a figure format; expected .png or .svg",
            ext(o.path)
        )),
    }
}

fn check_name(p: &Path) -> Result<&std::ffi::OsStr, String> {
    let Some(name) = p.file_name() else {
        return Err("has no file name; expected a file".into());
    };
    if name.len() > NAME_MAX {
        return Err(format!(
            "the file name has {} bytes; expected at most {NAME_MAX}",
            name.len()
        ));
    }
    Ok(name)
}

/// The run's outputs, checked before it starts; none may be one of its inputs.
pub fn for_run(n: &super::node::NodeArgs, config: Option<&Path>) -> Result<()> {
    let outs: Vec<_> = (n.candump.iter().map(|p| capture("--candump", p)))
        .chain(n.csv.iter().map(|p| file("--csv", p)))
        .chain(n.junit.iter().map(|p| file("--junit", p)))
        .collect();
    let inputs: Vec<(&str, &Path)> = (n.inject.iter().map(|p| ("--inject", p.as_path())))
        .chain(n.scenario.iter().map(|p| ("--scenario", p.as_path())))
        .chain(config.map(|p| ("--config", p)))
        .collect();
    check_with_inputs(&outs, &inputs)
}

/// A figure's format by its extension; a device or FIFO (which has none) gets a PNG.
pub fn figure_ext(p: &Path) -> &str {
    p.extension().and_then(|e| e.to_str()).unwrap_or("png")
}

fn ext(p: &Path) -> String {
    p.extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_and_shared_outputs_are_refused_by_name() {
        let d = tempfile::tempdir().unwrap();
        let a = d.path().join("a.log");
        let msg = |outs: &[Output]| check(outs).unwrap_err().to_string();
        assert!(msg(&[capture("--candump", &a), file("--csv", &a)]).contains("same file"));
        let b = d.path().join("x/../a.log");
        std::fs::create_dir(d.path().join("x")).unwrap();
        assert!(msg(&[capture("--candump", &a), capture("--candump", &b)]).contains("same file"));
        assert!(msg(&[figure("--plot", &d.path().join("x.jpg"))]).contains(".png or .svg"));
        assert!(msg(&[file("--out", d.path())]).contains("is a folder"));
        assert!(msg(&[file("--out", &d.path().join("no/x.csv"))]).contains("its folder"));
        let long = d.path().join("n".repeat(256));
        assert!(msg(&[file("--out", &long)]).contains("at most 255"));
        let ok = d.path().join("n".repeat(255));
        check(&[file("--out", &ok), file("--csv", Path::new("/dev/null"))]).unwrap();
        check(&[
            file("--a", Path::new("/dev/null")),
            file("--b", Path::new("/dev/null")),
        ])
        .unwrap();
        assert_eq!(
            std::fs::read_dir(d.path()).unwrap().count(),
            1,
            "nothing left behind"
        );
    }
}
