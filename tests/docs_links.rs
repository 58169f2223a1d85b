//! The repository stands on its own: nothing refers to documents outside it, every
//! "docs/model.md §n" citation names a section that exists, and every relative Markdown link
//! in the README and docs/ resolves to a file of the repository.

use std::path::{Path, PathBuf};

/// Text files of the repository that carry comments, messages or documentation.
fn repo_files() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = vec![root.join("README.md"), root.join("Cargo.toml")];
    let mut stack: Vec<PathBuf> = [
        "src", "tests", "docs", "benches", "examples", "python", ".ci",
    ]
    .iter()
    .map(|d| root.join(d))
    .filter(|d| d.is_dir())
    .collect();
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap().flatten() {
            let p = e.path();
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            if p.is_dir() {
                if !matches!(
                    name.as_str(),
                    "target" | "node_modules" | ".venv" | "vendor"
                ) {
                    stack.push(p);
                }
            } else if [".rs", ".md", ".toml", ".py", ".pyi", ".csv", ".txt", ""]
                .iter()
                .any(|ext| {
                    if ext.is_empty() {
                        name == "run"
                    } else {
                        name.ends_with(ext)
                    }
                })
            {
                out.push(p);
            }
        }
    }
    out
}

/// Section numbers that docs/model.md defines ("## 4. …" => 4).
fn model_sections() -> Vec<u32> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("docs/model.md")).unwrap();
    text.lines()
        .filter_map(|l| l.strip_prefix("## "))
        .filter_map(|l| l.split('.').next()?.trim().parse().ok())
        .collect()
}

#[test]
fn no_reference_outside_the_repository() {
    // Built by concatenation so that this file does not match itself.
    let banned = [
        format!("{}/spec", "shared"),
        format!("{}{}", "MODEL", ".md"),
        format!("{}{}", "INTERFACE", ".md"),
        format!("{} §", "MODEL"),
        format!("{}{}", "INTERFACE", "/"),
    ];
    let mut bad = Vec::new();
    for f in repo_files() {
        let Ok(text) = std::fs::read_to_string(&f) else {
            continue;
        };
        for (i, line) in text.lines().enumerate() {
            for b in &banned {
                if line.contains(b.as_str()) {
                    bad.push(format!("{}:{}: {line}", f.display(), i + 1));
                }
            }
        }
    }
    assert!(
        bad.is_empty(),
        "references outside the repository (cite docs/model.md §n or docs/interface.md):\n{}",
        bad.join("\n")
    );
}

#[test]
fn every_model_citation_names_an_existing_section() {
    let sections = model_sections();
    for n in 1..=13 {
        assert!(sections.contains(&n), "docs/model.md lacks §{n}");
    }
    let mut bad = Vec::new();
    let mut count = 0;
    for f in repo_files() {
        let Ok(text) = std::fs::read_to_string(&f) else {
            continue;
        };
        for (i, line) in text.lines().enumerate() {
            // Every "model.md §n" and the further "§m" of a list such as "§5, §7" on that line.
            let Some(pos) = line.find("model.md §") else {
                continue;
            };
            for part in line[pos..].split('§').skip(1) {
                let digits: String = part.chars().take_while(|c| c.is_ascii_digit()).collect();
                if let Ok(n) = digits.parse::<u32>() {
                    count += 1;
                    if !sections.contains(&n) {
                        bad.push(format!("{}:{}: §{n}: {line}", f.display(), i + 1));
                    }
                }
            }
        }
    }
    assert!(
        count > 50,
        "expected the code to cite docs/model.md, found {count}"
    );
    assert!(
        bad.is_empty(),
        "citations of missing sections:\n{}",
        bad.join("\n")
    );
}

#[test]
fn relative_markdown_links_resolve() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .canonicalize()
        .unwrap();
    let mut bad = Vec::new();
    for f in repo_files().into_iter().filter(|f| {
        f.extension().is_some_and(|e| e == "md") && !f.to_string_lossy().contains("/vendor/")
    }) {
        let text = std::fs::read_to_string(&f).unwrap();
        let dir = f.parent().unwrap();
        for (i, _) in text.match_indices("](") {
            let rest = &text[i + 2..];
            let Some(end) = rest.find(')') else { continue };
            let target = rest[..end].split('#').next().unwrap_or("");
            if target.is_empty() || target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            match dir.join(target).canonicalize() {
                Ok(p) if p.starts_with(&root) => {}
                Ok(_) => bad.push(format!(
                    "{}: {target} (outside the repository)",
                    f.display()
                )),
                Err(_) => bad.push(format!("{}: {target} (missing)", f.display())),
            }
        }
    }
    assert!(
        bad.is_empty(),
        "broken or external links:\n{}",
        bad.join("\n")
    );
}
