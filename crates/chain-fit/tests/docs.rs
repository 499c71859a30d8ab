//! The docs' tables of the sweep and collect columns match the code. (Every
//! help example of every tool runs in chain-testkit's help_examples test.)

use chain_testkit::repo_root;

#[test]
fn docs_name_the_sweep_and_collect_columns() {
    let doc = std::fs::read_to_string(repo_root().join("docs/fit.md")).unwrap();
    let section = |title: &str| -> String {
        let start = doc
            .find(title)
            .unwrap_or_else(|| panic!("docs/fit.md has no `{title}`"));
        let rest = &doc[start + title.len()..];
        rest[..rest.find("\n## ").unwrap_or(rest.len())].to_owned()
    };
    let sweep = section("## Sweep table");
    let mut at = 0;
    for name in chain_fit::sweep::LEADING
        .iter()
        .chain(chain_fit::sweep::RUN_COLUMNS.iter())
    {
        let pos = sweep[at..].find(&format!("`{name}`")).unwrap_or_else(|| {
            panic!("docs/fit.md, Sweep table: `{name}` missing or out of order")
        });
        at += pos;
    }
    let collect = section("## collect");
    let mut at = 0;
    for name in chain_fit::collect::COLUMNS {
        let pos = collect[at..]
            .find(&format!("`{name}`"))
            .unwrap_or_else(|| panic!("docs/fit.md, collect: `{name}` missing or out of order"));
        at += pos;
    }
}
