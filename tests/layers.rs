//! The layer rule of `docs/ARCHITECTURE.md` §2: `src/lib.rs` lists the layers in order, and a
//! module imports (`crate::<layer>`) only from its own layer and the layers listed before it.

use std::path::Path;

/// The layers, in the order `src/lib.rs`'s doc comment lists them.
fn layers() -> Vec<String> {
    let lib = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/src/lib.rs")).unwrap();
    lib.lines()
        .filter_map(|l| l.strip_prefix("//! * [`"))
        .filter_map(|l| l.split_once('`').map(|(name, _)| name.to_string()))
        .collect()
}

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn every_layer_imports_only_from_the_layers_before_it() {
    let order = layers();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    // lib.rs declares exactly the listed layers.
    let lib = std::fs::read_to_string(src.join("lib.rs")).unwrap();
    let mut declared: Vec<&str> = lib
        .lines()
        .filter_map(|l| l.strip_prefix("pub mod "))
        .map(|l| l.trim_end_matches(';'))
        .collect();
    declared.sort();
    let mut listed: Vec<&str> = order.iter().map(String::as_str).collect();
    listed.sort();
    assert_eq!(declared, listed, "src/lib.rs lists every layer it declares");

    let mut violations = Vec::new();
    for (rank, layer) in order.iter().enumerate() {
        let mut files = Vec::new();
        rust_files(&src.join(layer), &mut files);
        assert!(
            !files.is_empty(),
            "layer {layer} has files under src/{layer}/"
        );
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            for (n, line) in text.lines().enumerate() {
                let code = line.split("//").next().unwrap_or("");
                for (i, _) in code.match_indices("crate::") {
                    let used: String = code[i + "crate::".len()..]
                        .chars()
                        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                        .collect();
                    if let Some(r) = order.iter().position(|l| *l == used) {
                        if r > rank {
                            violations.push(format!(
                                "{}:{}: layer `{layer}` imports `{used}`, a later layer",
                                f.strip_prefix(env!("CARGO_MANIFEST_DIR"))
                                    .unwrap()
                                    .display(),
                                n + 1
                            ));
                        }
                    }
                }
            }
        }
    }
    assert!(violations.is_empty(), "{}", violations.join("\n"));
}

/// `docs/ARCHITECTURE.md`'s layer table lists the layers of `src/lib.rs`, in the same order.
#[test]
fn the_architecture_page_lists_the_same_layers() {
    let page =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/ARCHITECTURE.md"))
            .unwrap();
    let documented: Vec<String> = page
        .lines()
        .filter_map(|l| l.strip_prefix("| `"))
        .filter_map(|l| l.split_once("` |").map(|(name, _)| name.to_string()))
        // The layer table's first column is a bare module name; other tables name paths.
        .filter(|name| name.chars().all(|c| c.is_ascii_lowercase() || c == '_'))
        .collect();
    assert_eq!(documented, layers());
}
