//! The README stays true: its library example is the crate's doc test (which
//! `cargo test` runs), and its quickstart test command is the one `.ci/run`
//! calls.

use std::path::Path;

fn read(path: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The lines of the first fenced block opened by `fence` in `lines`.
fn fenced_block<'a>(lines: impl Iterator<Item = &'a str>, fence: &str) -> Vec<String> {
    lines
        .skip_while(|l| l.trim_end() != fence)
        .skip(1)
        .take_while(|l| l.trim_end() != "```")
        .map(|l| l.trim_end().to_string())
        .collect()
}

#[test]
fn library_example_is_the_doc_test() {
    let readme = read("README.md");
    let example = fenced_block(readme.lines(), "```rust");
    assert!(example.len() > 3, "README has a ```rust example");
    let lib = read("src/lib.rs");
    let doc_lines = lib
        .lines()
        .filter_map(|l| l.strip_prefix("//!"))
        .map(|l| l.strip_prefix(' ').unwrap_or(l));
    let doc_test = fenced_block(doc_lines, "```");
    assert_eq!(
        example, doc_test,
        "the README's library example should be the doc test of src/lib.rs"
    );
}

#[test]
fn quickstart_test_command_is_what_ci_runs() {
    let readme = read("README.md");
    let quickstart = readme
        .split("## Quickstart")
        .nth(1)
        .expect("a Quickstart section");
    // Each line without its trailing `# comment`.
    let commands: Vec<String> = fenced_block(quickstart.lines(), "```sh")
        .iter()
        .map(|l| l.split(" #").next().unwrap_or("").trim().to_string())
        .filter(|l| !l.is_empty())
        .collect();
    assert_eq!(
        commands.len(),
        2,
        "exactly two quickstart commands: {commands:?}"
    );
    assert_eq!(commands[0], "cargo run --release -- render -o default.png");
    let ci = read(".ci/run");
    assert!(
        ci.lines().any(|l| l.trim() == commands[1]),
        "the quickstart's test command '{}' should be a line of .ci/run",
        commands[1]
    );
    for check in [
        "cargo fmt --check",
        "cargo clippy --all-targets -- -D warnings",
    ] {
        assert!(
            ci.lines().any(|l| l.trim() == check),
            ".ci/run runs {check}"
        );
    }
}
