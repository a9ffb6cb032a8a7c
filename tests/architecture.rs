//! The crate DAG of `ARCHITECTURE.md` is enforced: every workspace crate has a row in its
//! dependency table, and no crate depends on a hydrobond crate its row does not allow.
//!
//! The dependencies come from `cargo metadata`, so a new `[dependencies]` line that breaks the
//! DAG fails here. Only normal and build dependencies count: dev-dependencies (tests building
//! a model from text, say) create no edge of the library DAG. External crates in a row are
//! documentation; only edges between hydrobond crates are checked.

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

/// The crate names of the table's rows (`hydrobond (root)` for the root package) and the
/// hydrobond crates each may depend on.
fn allowed_edges(
    architecture: &str,
    crates: &BTreeSet<String>,
) -> BTreeMap<String, BTreeSet<String>> {
    let section = architecture
        .split("## The dependency DAG")
        .nth(1)
        .expect("ARCHITECTURE.md has a `## The dependency DAG` section");
    let mut rows = BTreeMap::new();
    for line in section.lines().take_while(|l| !l.starts_with("## ")) {
        let cells: Vec<&str> = line
            .trim()
            .trim_matches('|')
            .split('|')
            .map(str::trim)
            .collect();
        let [name, allowed] = cells[..] else { continue };
        if !line.trim_start().starts_with('|') || name == "crate" || name.starts_with("---") {
            continue;
        }
        let name = name.trim_end_matches(" (root)").to_string();
        let allowed: BTreeSet<String> = if allowed.starts_with("all of the above") {
            crates.iter().filter(|c| **c != name).cloned().collect()
        } else {
            // `cranelift-*`, `faer (sparse LU)`: keep the first word of each entry.
            allowed
                .split(',')
                .filter_map(|entry| entry.split_whitespace().next())
                .filter(|word| crates.contains(*word))
                .map(str::to_string)
                .collect()
        };
        rows.insert(name, allowed);
    }
    rows
}

/// Each workspace crate's short name (`hydrobond-solve` → `solve`, the root → `hydrobond`) and
/// the workspace crates it depends on (normal and build dependencies).
fn workspace_edges() -> BTreeMap<String, BTreeSet<String>> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let output = Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata runs");
    assert!(
        output.status.success(),
        "cargo metadata failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let metadata: serde_json::Value =
        serde_json::from_slice(&output.stdout).expect("cargo metadata gives JSON");
    let short = |name: &str| name.strip_prefix("hydrobond-").unwrap_or(name).to_string();
    let packages = metadata["packages"].as_array().expect("a package list");
    let members: BTreeSet<String> = packages
        .iter()
        .filter_map(|p| p["name"].as_str())
        .map(str::to_string)
        .collect();
    packages
        .iter()
        .map(|package| {
            let name = package["name"].as_str().expect("a package name");
            let deps = package["dependencies"]
                .as_array()
                .expect("a dependency list")
                .iter()
                .filter(|d| d["kind"].as_str() != Some("dev"))
                .filter_map(|d| d["name"].as_str())
                .filter(|d| members.contains(*d))
                .map(short)
                .collect();
            (short(name), deps)
        })
        .collect()
}

fn violations(
    edges: &BTreeMap<String, BTreeSet<String>>,
    allowed: &BTreeMap<String, BTreeSet<String>>,
) -> Vec<String> {
    let mut out = Vec::new();
    for (krate, deps) in edges {
        let Some(may) = allowed.get(krate) else {
            out.push(format!(
                "crate `{krate}` has no row in ARCHITECTURE.md's dependency table"
            ));
            continue;
        };
        let may_list = if may.is_empty() {
            "no hydrobond crate".to_string()
        } else {
            may.iter().cloned().collect::<Vec<_>>().join(", ")
        };
        for dep in deps.difference(may) {
            out.push(format!(
                "`{krate}` depends on `{dep}`, which ARCHITECTURE.md's DAG does not allow \
                 (`{krate}` may depend on: {may_list})"
            ));
        }
    }
    out
}

#[test]
fn crate_dependencies_follow_the_architecture_dag() {
    let architecture = include_str!("../ARCHITECTURE.md");
    let edges = workspace_edges();
    let crates: BTreeSet<String> = edges.keys().cloned().collect();
    assert!(
        crates.contains("design") && crates.contains("hydrobond"),
        "{crates:?}"
    );
    let allowed = allowed_edges(architecture, &crates);
    let found = violations(&edges, &allowed);
    assert!(found.is_empty(), "{}", found.join("\n"));
    // Nothing depends on the root package (`anything → hydrobond` is forbidden).
    for (krate, deps) in &edges {
        assert!(
            !deps.contains("hydrobond"),
            "`{krate}` depends on the root package"
        );
    }
}

/// The check itself can fail: a forbidden edge is reported with the crate, the dependency and
/// what the row allows.
#[test]
fn a_forbidden_dependency_is_reported() {
    let architecture = include_str!("../ARCHITECTURE.md");
    let mut edges = workspace_edges();
    let crates: BTreeSet<String> = edges.keys().cloned().collect();
    let allowed = allowed_edges(architecture, &crates);
    edges
        .get_mut("solve")
        .expect("solve is a workspace crate")
        .insert("codegen".into());
    edges.insert("newcrate".into(), BTreeSet::new());
    let found = violations(&edges, &allowed);
    assert_eq!(found.len(), 2, "{found:?}");
    assert!(
        found
            .iter()
            .any(|v| v.starts_with("`solve` depends on `codegen`"))
    );
    assert!(found.iter().any(|v| v.contains("`newcrate` has no row")));
}
