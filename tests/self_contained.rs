//! The repository stands alone: no source, test, benchmark, shader, example or document names a
//! path into a folder beside the checkout; every `docs/MODEL.md §N` citation names a section
//! that exists; every file `docs/ARCHITECTURE.md` names exists; nothing cites an issue number
//! of a tracker that is not in the repository. (`.ci/run` runs the suite in a
//! fresh clone with nothing beside it, which catches a file that is only read, not named.)

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The folders and files whose text is checked.
const SCANNED_DIRS: &[&str] = &[
    ".ci", "benches", "docs", "examples", "shaders", "src", "tests",
];
const SCANNED_FILES: &[&str] = &["Cargo.toml", "README.md"];

/// Paths into the data, papers and notes that sit beside the repository on the machine it was
/// written on (split here so that this file does not name them itself).
const OUTSIDE: [&str; 4] = [
    concat!("..", "/shared"),
    concat!("shared", "/data"),
    concat!("shared", "/seeds"),
    concat!("/work", "/shared"),
];

/// Every UTF-8 file under `dir`, recursively, sorted (binary files are skipped).
fn text_files(dir: &Path, out: &mut Vec<(PathBuf, String)>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            text_files(&p, out);
        } else if let Ok(text) = std::fs::read_to_string(&p) {
            out.push((p, text));
        }
    }
}

/// The scanned files' texts with their paths relative to the repository.
fn scanned(dirs: &[&str], files: &[&str]) -> Vec<(String, String)> {
    let root = root();
    let mut out = Vec::new();
    for d in dirs {
        text_files(&root.join(d), &mut out);
    }
    for f in files {
        let p = root.join(f);
        let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        out.push((p, text));
    }
    out.into_iter()
        .map(|(p, t)| {
            let rel = p.strip_prefix(&root).unwrap_or(&p).display().to_string();
            (rel, t)
        })
        .collect()
}

#[test]
fn no_path_leads_outside_the_repository() {
    let files = scanned(SCANNED_DIRS, SCANNED_FILES);
    assert!(
        files.iter().any(|(p, _)| p.starts_with("src/")),
        "no sources found"
    );
    let mut found = Vec::new();
    for (path, text) in &files {
        for (i, line) in text.lines().enumerate() {
            if let Some(bad) = OUTSIDE.iter().find(|b| line.contains(*b)) {
                found.push(format!("{path}:{}: `{bad}` in: {}", i + 1, line.trim()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "paths outside the repository (a fresh clone has nothing beside it; commit what is \
         needed, e.g. under results/ or tests/data/):\n{}",
        found.join("\n")
    );
}

/// The word, a space or `#`, then a number: a citation of the project's tracker, which a clone
/// lacks. (The examples below are split so that this file does not cite one itself.)
fn cites_an_issue(line: &str) -> bool {
    let lower = line.to_lowercase();
    lower.match_indices("issue").any(|(i, m)| {
        let word_start = !lower[..i].ends_with(|c: char| c.is_alphanumeric());
        let rest = lower[i + m.len()..].trim_start_matches(' ');
        let rest = rest.strip_prefix('#').unwrap_or(rest);
        word_start && rest.starts_with(|c: char| c.is_ascii_digit())
    })
}

#[test]
fn no_text_cites_the_issue_tracker() {
    assert!(cites_an_issue(concat!(
        "/// The example of iss",
        "ue #3: a hover map"
    )));
    assert!(cites_an_issue(concat!(
        "//! Iss",
        "ue 6, \"Determinism\": the same spec"
    )));
    assert!(!cites_an_issue("the issue's bumblebee case; tissue 3"));
    let mut found = Vec::new();
    for (path, text) in scanned(SCANNED_DIRS, SCANNED_FILES) {
        for (i, line) in text.lines().enumerate() {
            if cites_an_issue(line) {
                found.push(format!("{path}:{}: {}", i + 1, line.trim()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "issue numbers mean nothing in a clone; say what the text is about instead:\n{}",
        found.join("\n")
    );
}

/// The section numbers of `docs/MODEL.md` (headings `## N. Title`).
fn model_sections() -> Vec<u32> {
    let text = std::fs::read_to_string(root().join("docs/MODEL.md")).unwrap();
    text.lines()
        .filter_map(|l| l.strip_prefix("## "))
        .filter_map(|h| h.split_once('.').and_then(|(n, _)| n.parse().ok()))
        .collect()
}

#[test]
fn model_md_citations_name_existing_sections() {
    let sections = model_sections();
    assert!(sections.len() >= 10, "docs/MODEL.md sections: {sections:?}");
    let mut sorted = sections.clone();
    sorted.sort();
    sorted.dedup();
    assert_eq!(
        sorted, sections,
        "docs/MODEL.md sections in order, once each"
    );

    // Split so that this line is no citation itself.
    let cite = concat!("MODEL", ".md");
    let mut found = Vec::new();
    let mut cited = 0;
    for (path, text) in scanned(SCANNED_DIRS, &[]) {
        for (i, line) in text.lines().enumerate() {
            for (at, _) in line.match_indices(cite) {
                let before = &line[..at];
                if !before.ends_with("docs/") {
                    found.push(format!("{path}:{}: cite it as docs/{cite}", i + 1));
                    continue;
                }
                let after = line[at + cite.len()..].trim_start_matches('`').trim_start();
                let Some(num) = after.strip_prefix('§') else {
                    continue;
                };
                let digits: String = num.chars().take_while(char::is_ascii_digit).collect();
                if digits.is_empty() {
                    continue; // `§N` as a placeholder
                }
                match digits.parse::<u32>() {
                    Ok(n) if sections.contains(&n) => cited += 1,
                    _ => found.push(format!(
                        "{path}:{}: docs/{cite} §{digits} is not a section ({sections:?})",
                        i + 1
                    )),
                }
            }
        }
    }
    assert!(found.is_empty(), "{}", found.join("\n"));
    assert!(cited > 0, "no docs/{cite} §N citation found");
}

/// Paths `src/…`, `tests/…`, `shaders/…` named in `text`: runs of path characters starting at
/// one of those folders (not inside a longer word), without a trailing full stop or comma.
fn named_paths(text: &str) -> Vec<String> {
    let is_path_char = |c: char| c.is_ascii_alphanumeric() || "_./<>*-".contains(c);
    let mut out = Vec::new();
    for start in ["src/", "tests/", "shaders/"] {
        for (at, _) in text.match_indices(start) {
            let prev = text[..at].chars().next_back();
            if prev.is_some_and(is_path_char) {
                continue;
            }
            let path: String = text[at..]
                .chars()
                .take_while(|&c| is_path_char(c))
                .collect();
            out.push(path.trim_end_matches(['.', ',']).to_string());
        }
    }
    out.sort();
    out.dedup();
    out
}

/// Whether a named path exists. A template (`src/core/kinematics/<family>.rs`) needs its
/// folder; a pattern with one `*` in the file name (`tests/paper_*.rs`) needs a match.
fn path_exists(root: &Path, path: &str) -> bool {
    if let Some(i) = path.find('<') {
        let folder = &path[..path[..i].rfind('/').map_or(0, |j| j + 1)];
        return root.join(folder).is_dir();
    }
    let Some(star) = path.find('*') else {
        return root.join(path).exists();
    };
    let slash = path[..star].rfind('/').map_or(0, |j| j + 1);
    let (folder, name) = (&path[..slash], &path[slash..]);
    let Some((prefix, suffix)) = name.split_once('*') else {
        return false;
    };
    if suffix.contains(['*', '/']) {
        return false;
    }
    std::fs::read_dir(root.join(folder)).is_ok_and(|rd| {
        rd.filter_map(Result::ok).any(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.len() >= prefix.len() + suffix.len() && n.starts_with(prefix) && n.ends_with(suffix)
        })
    })
}

#[test]
fn architecture_names_existing_files() {
    let text = std::fs::read_to_string(root().join("docs/ARCHITECTURE.md")).unwrap();
    let paths = named_paths(&text);
    assert!(
        paths.iter().filter(|p| p.ends_with(".rs")).count() >= 10,
        "{paths:?}"
    );
    let root = root();
    let missing: Vec<&String> = paths.iter().filter(|p| !path_exists(&root, p)).collect();
    assert!(
        missing.is_empty(),
        "docs/ARCHITECTURE.md names paths that do not exist: {missing:?}"
    );
}

/// Every `src/…`, `tests/…` or `shaders/…` path that the README, the docs, the code's comments
/// and the shaders name exists (a file moved without its mentions is caught here).
#[test]
fn the_readme_the_docs_and_the_code_name_existing_files() {
    let root = root();
    let mut texts = vec!["README.md".to_string(), "docs/MODEL.md".to_string()];
    for dir in ["src", "shaders", "benches"] {
        let mut stack = vec![root.join(dir)];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).unwrap().flatten() {
                let p = e.path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().is_some_and(|x| x == "rs" || x == "wgsl") {
                    texts.push(p.strip_prefix(&root).unwrap().display().to_string());
                }
            }
        }
    }
    let mut missing = Vec::new();
    for t in &texts {
        let text = std::fs::read_to_string(root.join(t)).unwrap();
        for p in named_paths(&text) {
            if !path_exists(&root, &p) {
                missing.push(format!("{t}: {p}"));
            }
        }
    }
    assert!(texts.len() > 50, "{texts:?}");
    assert!(missing.is_empty(), "paths that do not exist: {missing:#?}");
}

#[test]
fn named_paths_reads_the_forms_the_page_uses() {
    let text = "see `src/backend/mod.rs`, src/core/kinematics/<family>.rs. and mysrc/x.rs or \
                shaders/*.wgsl and tests/paper_*.rs";
    let paths = named_paths(text);
    assert_eq!(
        paths,
        [
            "shaders/*.wgsl",
            "src/backend/mod.rs",
            "src/core/kinematics/<family>.rs",
            "tests/paper_*.rs"
        ]
    );
    let root = root();
    assert!(paths.iter().all(|p| path_exists(&root, p)), "{paths:?}");
    for absent in [
        "src/nowhere.rs",
        "src/nowhere/<x>.rs",
        "tests/nothing_*.rs",
        "src/*/x.rs",
    ] {
        assert!(!path_exists(&root, absent), "{absent}");
    }
}
