//! The structure drawn from the imports: every `crate::…` and `super::…`
//! path in src/ is an arrow from the module that writes it to the module it
//! names. Arrows between a module and its own ancestors are the module's
//! interface (a child using its parent's trait); every other arrow is
//! lifted to the two siblings under their lowest common ancestor, and at
//! every level those sibling graphs must have no cycle: no room reaches
//! back up into a room that depends on it.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

type Module = Vec<String>;

/// Every module of the crate with its source (comments removed).
fn modules(src: &Path) -> BTreeMap<Module, String> {
    let mut out = BTreeMap::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).expect("read src") {
            let path = entry.expect("dir entry").path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            if path.extension().is_none_or(|e| e != "rs") {
                continue;
            }
            let rel = path.strip_prefix(src).unwrap().with_extension("");
            let mut m: Module = rel
                .iter()
                .map(|s| s.to_string_lossy().into_owned())
                .collect();
            if m.last().is_some_and(|s| s == "mod") {
                m.pop();
            }
            if m == ["lib"] || m == ["main"] {
                m.clear();
            }
            let text = std::fs::read_to_string(&path).expect("read source");
            let code: String = text
                .lines()
                .map(|l| l.split("//").next().unwrap_or(""))
                .collect::<Vec<_>>()
                .join("\n");
            out.insert(m, code);
        }
    }
    out
}

fn is_segment(s: &str) -> bool {
    s.chars()
        .next()
        .is_some_and(|c| c.is_ascii_lowercase() || c == '_')
        && s.chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
}

/// The paths a `use`-tree or path expression after `prefix::` names.
fn expand(prefix: &[String], rest: &str, out: &mut Vec<Module>) {
    let rest = rest.trim_start();
    if let Some(inner) = rest.strip_prefix('{') {
        let (mut depth, mut item, mut items) = (0, String::new(), Vec::new());
        for c in inner.chars() {
            match c {
                '{' => depth += 1,
                '}' if depth == 0 => {
                    items.push(std::mem::take(&mut item));
                    break;
                }
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    items.push(std::mem::take(&mut item));
                    continue;
                }
                _ => {}
            }
            item.push(c);
        }
        for it in items {
            let it = it.trim();
            let head: String = it
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            if head == "self" || (!head.is_empty() && !is_segment(&head)) {
                out.push(prefix.to_vec());
            } else if !head.is_empty() {
                let mut p = prefix.to_vec();
                p.push(head.clone());
                match it[head.len()..].trim_start().strip_prefix("::") {
                    Some(tail) => expand(&p, tail, out),
                    None => out.push(p),
                }
            }
        }
        return;
    }
    let mut path = prefix.to_vec();
    let mut tail = rest;
    loop {
        let seg: String = tail
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        if !is_segment(&seg) {
            break;
        }
        path.push(seg.clone());
        match tail[seg.len()..].strip_prefix("::") {
            Some(t) if t.starts_with('{') => return expand(&path, t, out),
            Some(t) => tail = t,
            None => break,
        }
    }
    out.push(path);
}

/// The modules `code` (of module `me`) refers to by path.
fn references(me: &Module, code: &str) -> Vec<Module> {
    let mut out = Vec::new();
    for (i, _) in code.match_indices("::") {
        let before = &code[..i];
        let word: String = before
            .chars()
            .rev()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect::<String>()
            .chars()
            .rev()
            .collect();
        let start = i - word.len();
        let preceded = code[..start].chars().next_back();
        if preceded.is_some_and(|c| c == ':' || c.is_ascii_alphanumeric() || c == '_') {
            continue;
        }
        let mut rest = &code[i + 2..];
        match word.as_str() {
            "crate" => expand(&[], rest, &mut out),
            "super" => {
                let mut base = me[..me.len().saturating_sub(1)].to_vec();
                while let Some(r) = rest.strip_prefix("super::") {
                    base.pop();
                    rest = r;
                }
                expand(&base, rest, &mut out);
            }
            _ => {}
        }
    }
    out
}

/// Sibling arrows per level: (common ancestor) → {(from child, to child)}.
fn sibling_arrows(
    modules: &BTreeMap<Module, String>,
) -> BTreeMap<Module, BTreeSet<(String, String)>> {
    let known: BTreeSet<&Module> = modules.keys().collect();
    let resolve = |p: &Module| -> Module {
        (0..=p.len())
            .rev()
            .map(|k| p[..k].to_vec())
            .find(|m| known.contains(m))
            .unwrap_or_default()
    };
    let mut arrows: BTreeMap<Module, BTreeSet<(String, String)>> = BTreeMap::new();
    for (me, code) in modules {
        for r in references(me, code) {
            let to = resolve(&r);
            if to.starts_with(me) || me.starts_with(&to) {
                continue;
            }
            let k = me.iter().zip(&to).take_while(|(a, b)| a == b).count();
            arrows
                .entry(me[..k].to_vec())
                .or_default()
                .insert((me[k].clone(), to[k].clone()));
        }
    }
    arrows
}

/// The arrows that lie on a cycle.
fn on_cycles(arrows: &BTreeSet<(String, String)>) -> Vec<(String, String)> {
    let reaches = |from: &str, to: &str| {
        let mut seen = BTreeSet::new();
        let mut stack = vec![from.to_string()];
        while let Some(v) = stack.pop() {
            if v == to {
                return true;
            }
            for (a, b) in arrows {
                if *a == v && seen.insert(b.clone()) {
                    stack.push(b.clone());
                }
            }
        }
        false
    };
    arrows
        .iter()
        .filter(|(a, b)| reaches(b, a))
        .cloned()
        .collect()
}

#[test]
fn the_module_graph_has_no_cycle_at_any_level() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let modules = modules(&src);
    assert!(modules.len() > 40, "found only {} modules", modules.len());
    let arrows = sibling_arrows(&modules);
    // The rooms every other one rests on are reached from the top.
    let top = &arrows[&Vec::new()];
    for (from, to) in [
        ("cli", "sweep"),
        ("sweep", "run"),
        ("run", "referee"),
        ("referee", "lp"),
    ] {
        assert!(
            top.contains(&(from.into(), to.into())),
            "{from} → {to} not seen"
        );
    }
    let mut cycles = Vec::new();
    for (level, set) in &arrows {
        for (a, b) in on_cycles(set) {
            cycles.push(format!("{}: {a} → {b}", level.join("::")));
        }
    }
    assert!(
        cycles.is_empty(),
        "arrows on a cycle:\n{}",
        cycles.join("\n")
    );
}

/// The check finds a cycle where there is one: two sibling rooms naming
/// each other through `use` trees and `super::`, nested braces included.
#[test]
fn a_cycle_is_found() {
    let m = |p: &str| -> Module { p.split('/').map(String::from).collect() };
    let mut modules = BTreeMap::new();
    modules.insert(Vec::new(), "pub mod report; pub mod store;".to_string());
    modules.insert(m("report"), "pub mod tables; pub mod figures;".to_string());
    modules.insert(
        m("report/tables"),
        "use super::{figures::{self, Note}, Foo};".into(),
    );
    modules.insert(
        m("report/figures"),
        "fn f() { crate::report::tables::csv(); }".into(),
    );
    modules.insert(m("store"), "use crate::report::Results;".into());
    let arrows = sibling_arrows(&modules);
    let report = &arrows[&m("report")];
    assert_eq!(on_cycles(report).len(), 2, "{report:?}");
    // A child naming its ancestor is not an arrow; a downward one is.
    assert!(on_cycles(&arrows[&Vec::new()]).is_empty());
    assert!(arrows[&Vec::new()].contains(&("store".into(), "report".into())));
}

/// The report's keys follow from the registration alone — the reference
/// rows, the LP-free learners, then the joint-form LP learners per LP
/// method, per solver named on its own (`native`), then the factored form,
/// each group in `learners!` order — and every committed report lists its
/// rows in that order, so deriving the keys changed no output.
#[test]
fn the_report_keys_come_from_the_registration_in_the_order_reports_have() {
    use uavcj::learn::Algorithm;
    use uavcj::store::LearnerLpForm;
    let all = Algorithm::ALL;
    let names = |f: &dyn Fn(&Algorithm) -> bool| -> Vec<String> {
        all.iter()
            .filter(|a| f(a))
            .map(|a| a.as_str().to_string())
            .collect()
    };
    let joint = names(&|a| a.lp_forms().contains(&LearnerLpForm::Joint));
    let mut expected = names(&|a| a.is_reference());
    expected.extend(names(&|a| !a.is_reference() && !a.uses_lp()));
    expected.extend(
        joint
            .iter()
            .flat_map(|a| [format!("{a}-ds"), format!("{a}-ipm")]),
    );
    expected.extend(joint.iter().map(|a| format!("{a}-native")));
    let factored = names(&|a| a.lp_forms().contains(&LearnerLpForm::Factored));
    expected.extend(factored.iter().map(|a| format!("{a}-factored")));
    let keys = uavcj::report::algorithm_keys();
    assert_eq!(
        keys,
        &expected.iter().map(String::as_str).collect::<Vec<_>>()[..]
    );
    // Every committed quality table has its rows of a size in that order.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("results");
    let mut checked = 0;
    for grid in std::fs::read_dir(&root).unwrap() {
        let Ok(text) = std::fs::read_to_string(grid.unwrap().path().join("quality.csv")) else {
            continue;
        };
        let mut last: Option<(String, usize)> = None;
        for line in text.lines().skip(1) {
            let mut cols = line.split(',');
            let (size, key) = (cols.next().unwrap(), cols.next().unwrap());
            let rank = uavcj::report::key_rank(key);
            assert!(rank < keys.len(), "{key} is not a report key");
            if let Some((s, r)) = &last {
                assert!(
                    s != size || *r < rank,
                    "{size}: {key} out of order in {line}"
                );
            }
            last = Some((size.to_string(), rank));
            checked += 1;
        }
    }
    assert!(checked > 50, "{checked} rows");
}

/// A registered learner shows up everywhere learners are listed: the
/// report's keys, the `run` help, the benchmarks' list and the palette; a
/// new learner is one file and one registration line (the test-only
/// learner `learn::toy` proves it, `src/lib.rs`).
#[test]
fn every_registered_learner_is_listed_everywhere() {
    use uavcj::learn::{Algorithm, variants};
    use uavcj::report::figures::palette;
    let keys = uavcj::report::algorithm_keys();
    let help = |flag: &str| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_uavcj"))
            .args(["run", flag])
            .output()
            .expect("uavcj runs");
        assert!(out.status.success());
        String::from_utf8(out.stdout).unwrap()
    };
    let (long, short) = (help("--help"), help("-h"));
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let benches = std::fs::read_to_string(root.join("benches/learn.rs")).unwrap();
    assert!(
        benches.contains("uavcj::learn::variants()"),
        "benches/learn.rs lists the registered variants"
    );
    for a in Algorithm::ALL {
        let name = a.as_str();
        let mine: Vec<&str> = keys
            .iter()
            .copied()
            .filter(|k| *k == name || k.split_once('-').is_some_and(|(p, _)| p == name))
            .collect();
        assert!(!mine.is_empty(), "{name} has no report key");
        assert_eq!(
            a.uses_lp(),
            mine.iter().all(|k| k.contains('-')),
            "{name}: {mine:?}"
        );
        assert!(
            long.contains(&format!("  {name} ")),
            "{name} is not in `run --help`"
        );
        assert!(short.contains(name), "{name} is not in `run -h`");
        assert!(
            long.contains(a.about()),
            "{name}'s line is not in `run --help`"
        );
        if !a.is_reference() {
            assert!(
                long.contains(&format!("{name}.<key>")),
                "{name}'s table is not in `run --help`"
            );
            for k in &mine {
                assert!(
                    palette::learners().iter().any(|(p, _)| p == k),
                    "{k} has no style in report/figures/palette.rs"
                );
            }
        }
    }
    // The benches run every variant but the reference rows.
    let benched: Vec<String> = variants()
        .into_iter()
        .filter(|v| !v.algorithm.is_reference())
        .map(|v| v.key)
        .collect();
    let learners: Vec<&str> = keys
        .iter()
        .copied()
        .filter(|k| !uavcj::report::is_reference_key(k))
        .collect();
    assert_eq!(benched, learners);
}

/// The places in `code` (Rust source) that name the crate's command-line
/// module: `uavcj::cli` as a path, or `cli` inside a `use uavcj::{…}`
/// group; comments and whitespace are ignored. Returns each hit's text.
fn cli_imports(code: &str) -> Vec<String> {
    let code: String = code
        .lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
        .chars()
        .filter(|c| !c.is_whitespace())
        .collect();
    let ident = |c: char| c.is_ascii_alphanumeric() || c == '_';
    let mut hits = Vec::new();
    for (at, _) in code.match_indices("uavcj::") {
        let rest = &code[at + "uavcj::".len()..];
        if rest.starts_with("cli") && !rest["cli".len()..].starts_with(ident) {
            hits.push(format!("uavcj::{}", &rest[..rest.len().min(40)]));
        } else if let Some(group) = rest.strip_prefix('{') {
            let (mut depth, mut item) = (0, String::new());
            let mut items = Vec::new();
            for c in group.chars() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        items.push(std::mem::take(&mut item));
                        continue;
                    }
                    _ => {}
                }
                item.push(c);
            }
            items.push(item);
            for it in items {
                if it == "cli" || it.starts_with("cli::") || it.starts_with("clias") {
                    hits.push(format!("uavcj::{{{it}}}"));
                }
            }
        }
    }
    hits
}

#[test]
fn the_python_binding_never_imports_the_command_line() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("python/src");
    let mut scanned = 0;
    let mut stack = vec![dir];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).expect("read python/src") {
            let path = entry.expect("dir entry").path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            if path.extension().is_none_or(|e| e != "rs") {
                continue;
            }
            let text = std::fs::read_to_string(&path).expect("read source");
            scanned += 1;
            let hits = cli_imports(&text);
            assert!(
                hits.is_empty(),
                "{} imports the command line ({}); the binding binds library functions only",
                path.display(),
                hits.join(", ")
            );
        }
    }
    assert!(scanned > 0, "no Rust source found under python/src");
}

#[test]
fn a_cli_import_is_found() {
    for code in [
        "use uavcj::cli::run::to_json;",
        "fn f() { uavcj::cli::out(\"x\"); }",
        "use uavcj::{game::Game, cli};",
        "use uavcj::{\n    cli::sweep::SweepArgs,\n    referee,\n};",
        "use uavcj::{cli as c};",
    ] {
        assert!(!cli_imports(code).is_empty(), "missed in {code:?}");
    }
    for code in [
        "use uavcj::game::Game;",
        "use uavcj::{client, game::cli};",
        "// use uavcj::cli::out;",
        "fn f() { uavcj::climate(); }",
    ] {
        assert!(cli_imports(code).is_empty(), "false hit in {code:?}");
    }
}
