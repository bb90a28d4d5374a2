//! The module graph's check (a test build only): every `crate::` path in a top-level
//! module's files names a module on a lower floor of [`FLOORS`], or one earlier on its own
//! floor, so the graph has no cycle and no arrow up. `lib.rs`'s table of contents gives the
//! same floors in words.

/// The top-level modules, bottom floor first; on a floor, a module may use the ones before
/// it.
const FLOORS: &[(&str, &[&str])] = &[
    ("leaf", &["math", "rng", "digest", "memory"]),
    ("model", &["packing", "psd", "limits", "jobspec", "adhesion"]),
    ("engine", &["engine"]),
    ("analysis", &["analysis"]),
    ("export", &["export"]),
    ("figures", &["figures"]),
    ("budget", &["budget"]),
    ("job", &["job"]),
    ("study", &["study"]),
    ("preview", &["preview"]),
    ("cli", &["cli"]),
    ("server", &["server"]),
];

#[cfg(test)]
mod tests {
    use super::FLOORS;
    use std::path::Path;

    /// The rank of a module in [`FLOORS`] read bottom up.
    fn rank(name: &str) -> Option<usize> {
        FLOORS.iter().flat_map(|(_, ms)| ms.iter()).position(|m| *m == name)
    }

    /// Every `crate::NAME` of `text` outside `//` comments.
    fn crate_paths(text: &str) -> Vec<String> {
        let mut names = Vec::new();
        for line in text.lines() {
            let code = line.split("//").next().unwrap_or("");
            let mut rest = code;
            while let Some(i) = rest.find("crate::") {
                rest = &rest[i + "crate::".len()..];
                let name: String =
                    rest.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
                names.push(name);
            }
        }
        names
    }

    fn files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).expect("src is readable") {
            let p = e.expect("a directory entry").path();
            if p.is_dir() {
                files(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }

    #[test]
    fn no_module_imports_one_above_it() {
        let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
        let mut all = Vec::new();
        files(&src, &mut all);
        let mut wrong = Vec::new();
        let mut seen = 0;
        for path in all {
            let rel = path.strip_prefix(&src).expect("under src");
            let first = rel.components().next().expect("a file").as_os_str().to_string_lossy();
            let module = first.trim_end_matches(".rs").to_string();
            if ["lib", "main", "layers"].contains(&module.as_str()) {
                continue;
            }
            let from = rank(&module).unwrap_or_else(|| panic!("{module} is on no floor"));
            let text = std::fs::read_to_string(&path).expect("a readable source file");
            for to in crate_paths(&text) {
                seen += 1;
                match rank(&to) {
                    Some(r) if r < from || to == module => {}
                    _ => wrong.push(format!("{}: crate::{to}", rel.display())),
                }
            }
        }
        assert!(seen > 100, "the scan found the crate's imports ({seen})");
        assert!(wrong.is_empty(), "imports that point up or sideways:\n{}", wrong.join("\n"));
    }
}
