//! The docs hold together: every relative link in README.md, ARCHITECTURE.md and docs/**/*.md
//! names a file that exists and, with an `#anchor`, a heading of that page (GitHub's slugs), and
//! README.md stays a front door of at most 300 lines.
//!
//! Links are `[text](target)` (images too) and `[label]: target` definitions, outside fenced and
//! indented code blocks and inline code; http(s):// and mailto: links are not followed.

use std::collections::{HashMap, HashSet};
use std::fs;
use std::path::{Path, PathBuf};

const README_MAX_LINES: usize = 300;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// README.md, ARCHITECTURE.md and every *.md under docs/, in a stable order.
fn pages(root: &Path) -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let entries = fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        for entry in entries {
            let path = entry.expect("a directory entry").path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|x| x == "md") {
                out.push(path);
            }
        }
    }
    let mut docs = Vec::new();
    walk(&root.join("docs"), &mut docs);
    docs.sort();
    let mut all = vec![root.join("README.md"), root.join("ARCHITECTURE.md")];
    all.extend(docs);
    all
}

fn read(path: &Path) -> String {
    fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A fence's opening (``` or ~~~, at most 3 spaces in): its character and length.
fn fence(line: &str) -> Option<(char, usize)> {
    let t = line.trim_start_matches(' ');
    if line.len() - t.len() > 3 {
        return None;
    }
    let c = t.chars().next().filter(|c| *c == '`' || *c == '~')?;
    let n = t.chars().take_while(|x| *x == c).count();
    // A backtick fence's info string has no backtick (else it is inline code).
    let info_ok = c == '~' || !t[n..].contains('`');
    (n >= 3 && info_ok).then_some((c, n))
}

/// The lines (1-based numbers) that are prose: outside fenced code and indented code blocks.
/// A line indented 4 spaces (or a tab) after a blank line or after such a line is code; that
/// skips the odd nested list paragraph too, which only errs towards checking less.
fn prose_lines(text: &str) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let mut open: Option<(char, usize)> = None;
    let (mut after_blank, mut in_code) = (true, false);
    for (i, line) in text.lines().enumerate() {
        if let Some((c, n)) = open {
            let closes = fence(line).is_some_and(|(d, m)| d == c && m >= n)
                && line.trim().chars().all(|x| x == c);
            if closes {
                open = None;
            }
            continue;
        }
        if let Some(f) = fence(line) {
            open = Some(f);
            continue;
        }
        let blank = line.trim().is_empty();
        let indented = line.starts_with("    ") || line.starts_with('\t');
        if !blank && indented && (after_blank || in_code) {
            in_code = true;
            continue;
        }
        // A blank line does not end an indented block; the next line of text does.
        in_code = in_code && blank;
        after_blank = blank;
        out.push((i + 1, line));
    }
    out
}

/// The line with its inline code spans (`…`, ``…``) blanked; an unmatched run of backticks is
/// literal.
fn blank_code_spans(line: &str) -> String {
    let chars: Vec<char> = line.chars().collect();
    let mut out = String::with_capacity(line.len());
    let mut i = 0;
    while i < chars.len() {
        if chars[i] != '`' {
            out.push(chars[i]);
            i += 1;
            continue;
        }
        let n = chars[i..].iter().take_while(|c| **c == '`').count();
        let mut j = i + n;
        let mut close = None;
        while j < chars.len() {
            let m = chars[j..].iter().take_while(|c| **c == '`').count();
            if m == n {
                close = Some(j);
                break;
            }
            j += m.max(1);
        }
        match close {
            Some(j) => {
                out.extend(std::iter::repeat_n(' ', j + n - i));
                i = j + n;
            }
            None => {
                out.extend(std::iter::repeat_n('`', n));
                i += n;
            }
        }
    }
    out
}

/// The targets of the links on one prose line: `[text](target "title")`, `[text](<target>)`,
/// images, links around images, and a `[label]: target` definition.
fn link_targets(line: &str) -> Vec<String> {
    let line = blank_code_spans(line);
    let chars: Vec<char> = line.chars().collect();
    let mut targets = Vec::new();
    let definition = line
        .trim_start()
        .strip_prefix('[')
        .and_then(|r| r.split_once("]:"));
    if let Some((label, rest)) = definition
        && !label.starts_with('^')
        && let Some(t) = rest.split_whitespace().next()
    {
        targets.push(t.trim_matches(['<', '>']).to_string());
    }
    let (mut i, mut open) = (0, 0usize);
    while i < chars.len() {
        match chars[i] {
            '\\' => i += 1,
            '[' => open += 1,
            ']' if open > 0 => {
                open -= 1;
                if chars.get(i + 1) == Some(&'(') {
                    let (inner, end) = parenthesised(&chars, i + 2);
                    if let Some(t) = inner.split_whitespace().next() {
                        targets.push(t.trim_matches(['<', '>']).to_string());
                    }
                    i = end;
                }
            }
            _ => {}
        }
        i += 1;
    }
    targets
}

/// What stands between `(` (before `start`) and its matching `)`, and where that `)` is.
fn parenthesised(chars: &[char], start: usize) -> (String, usize) {
    let mut depth = 1;
    let mut j = start;
    while j < chars.len() {
        match chars[j] {
            '(' => depth += 1,
            ')' if depth == 1 => break,
            ')' => depth -= 1,
            _ => {}
        }
        j += 1;
    }
    (chars[start..j].iter().collect(), j)
}

/// GitHub's anchor for a heading's text: lowercase, only letters, digits, spaces, hyphens and
/// underscores kept, each space a hyphen.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || matches!(c, ' ' | '-' | '_'))
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// An ATX heading's text (`## Text ##`), or None.
fn atx_heading(line: &str) -> Option<&str> {
    let t = line.trim_start_matches(' ');
    if line.len() - t.len() > 3 {
        return None;
    }
    let level = t.chars().take_while(|c| *c == '#').count();
    let rest = &t[level..];
    if !(1..=6).contains(&level) || !(rest.is_empty() || rest.starts_with([' ', '\t'])) {
        return None;
    }
    let rest = rest.trim();
    let closed = rest.trim_end_matches('#');
    Some(if closed.is_empty() || closed.ends_with(' ') {
        closed.trim_end()
    } else {
        rest
    })
}

/// Every anchor a page's headings give (ATX, and setext under a line of text), a repeated
/// heading's anchor with -1, -2, … as GitHub gives it.
fn anchors(text: &str) -> HashSet<String> {
    let lines = prose_lines(text);
    let mut seen: HashMap<String, usize> = HashMap::new();
    let mut out = HashSet::new();
    for (k, (n, line)) in lines.iter().enumerate() {
        let underline = |c: char| {
            let t = line.trim();
            !t.is_empty() && t.chars().all(|x| x == c) && line.len() - line.trim_start().len() <= 3
        };
        let previous = k
            .checked_sub(1)
            .map(|p| lines[p])
            .filter(|(m, _)| *m + 1 == *n);
        let setext = previous
            .map(|(_, p)| p.trim())
            .filter(|p| !p.is_empty() && !p.starts_with(['#', '|', '-', '*', '>']))
            .filter(|_| underline('=') || underline('-'));
        let Some(heading) = atx_heading(line).or(setext) else {
            continue;
        };
        let base = slug(heading);
        let count = seen.entry(base.clone()).or_insert(0);
        out.insert(if *count == 0 {
            base
        } else {
            format!("{base}-{count}")
        });
        *count += 1;
    }
    out
}

/// `%20` and its kind decoded, as a browser does before it asks for the file.
fn percent_decoded(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = b
            .get(i + 1..i + 3)
            .and_then(|h| std::str::from_utf8(h).ok());
        match hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
            Some(v) if b[i] == b'%' => {
                out.push(v);
                i += 3;
            }
            _ => {
                out.push(b[i]);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// The path from the top of the repository, with `..` taken out.
fn relative(root: &Path, path: &Path) -> String {
    let mut parts: Vec<_> = Vec::new();
    for c in path.strip_prefix(root).unwrap_or(path).components() {
        match c {
            std::path::Component::ParentDir => {
                parts.pop();
            }
            c => parts.push(c),
        }
    }
    parts.iter().collect::<PathBuf>().display().to_string()
}

/// Why a link from `page` to `target` is broken, or None if it is not.
fn broken(
    root: &Path,
    page: &Path,
    target: &str,
    cache: &mut HashMap<PathBuf, HashSet<String>>,
) -> Option<String> {
    let lower = target.to_ascii_lowercase();
    if ["http://", "https://", "mailto:"]
        .iter()
        .any(|p| lower.starts_with(p))
    {
        return None;
    }
    let (path, anchor) = target.split_once('#').unwrap_or((target, ""));
    let path = percent_decoded(path);
    let file = match path.strip_prefix('/') {
        _ if path.is_empty() => page.to_path_buf(),
        Some(from_top) => root.join(from_top),
        None => page.parent().expect("a page's folder").join(&path),
    };
    if !file.exists() {
        return Some(format!("no such file: {}", relative(root, &file)));
    }
    if anchor.is_empty() {
        return None;
    }
    if file.extension().is_none_or(|x| x != "md") {
        let line_anchor = anchor.strip_prefix('L').is_some_and(|r| {
            r.split("-L")
                .all(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
        });
        return (!line_anchor).then(|| {
            format!(
                "#{anchor} into {}, which is not markdown",
                relative(root, &file)
            )
        });
    }
    let known = cache
        .entry(file.clone())
        .or_insert_with(|| anchors(&read(&file)));
    let anchor = percent_decoded(anchor);
    (!known.contains(&anchor)).then(|| {
        format!(
            "no heading of {} has the anchor #{anchor}",
            relative(root, &file)
        )
    })
}

#[test]
fn every_relative_link_in_the_docs_resolves() {
    let root = root();
    let pages = pages(&root);
    assert!(pages.len() > 2, "no pages under docs/");
    let mut cache = HashMap::new();
    let (mut problems, mut checked) = (Vec::new(), 0);
    for page in &pages {
        let text = read(page);
        for (n, line) in prose_lines(&text) {
            for target in link_targets(line) {
                checked += 1;
                if let Some(why) = broken(&root, page, &target, &mut cache) {
                    problems.push(format!("{}:{n}: {target} ({why})", relative(&root, page)));
                }
            }
        }
    }
    assert!(checked > 0, "no links found in {} pages", pages.len());
    assert!(
        problems.is_empty(),
        "{} broken links of {checked}:\n{}",
        problems.len(),
        problems.join("\n")
    );
}

#[test]
fn the_readme_is_a_front_door_of_at_most_300_lines() {
    let lines = read(&root().join("README.md")).lines().count();
    assert!(
        lines <= README_MAX_LINES,
        "README.md has {lines} lines, at most {README_MAX_LINES}: move the rest into docs/"
    );
}

#[test]
fn slugs_are_githubs() {
    assert_eq!(
        slug("The 300 km/h class (`r1` … `r8`)"),
        "the-300-kmh-class-r1--r8"
    );
    assert_eq!(
        slug("Forged frames: the guards"),
        "forged-frames-the-guards"
    );
    assert_eq!(slug("Late ticks: the rules"), "late-ticks-the-rules");
    let page = "# A\n\n## Notes\n\n## Notes ##\n\nSetext\n------\n\n```\n## Not a heading\n```\n";
    let got = anchors(page);
    let want: HashSet<String> = ["a", "notes", "notes-1", "setext"].map(String::from).into();
    assert_eq!(got, want);
}

#[test]
fn links_in_code_are_not_links() {
    let page = "[a](x.md) `[b](y.md)` ``[c](`z`)``\n\n    [d](indented.md)\n\n~~~\n[e](fenced.md)\n~~~\n[f](g.md#h) and ![i](j.png) in [![k](l.svg)](m.md)\n[n]: <o.md>\nx](not.md) [0, 1] (p)\n";
    let found: Vec<String> = prose_lines(page)
        .into_iter()
        .flat_map(|(_, l)| link_targets(l))
        .collect();
    assert_eq!(found, ["x.md", "g.md#h", "j.png", "l.svg", "m.md", "o.md"]);
}
