//! The layers `src/lib.rs` declares are the layers the code has: every path from one top-level
//! module into another (`crate::x`, `super::x` reaching the crate root, the items of a
//! `crate::{a, b::c}` group) goes to a module listed before it. No exceptions list.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// The declared order: the numbered list of `` [`module`] `` items in lib.rs's docs.
fn declared(lib: &str) -> Vec<String> {
    lib.lines()
        .filter_map(|l| l.strip_prefix("//! "))
        .filter_map(|l| {
            let (n, rest) = l.split_once(". [`")?;
            n.trim().parse::<u32>().ok()?;
            Some(rest.split_once("`]")?.0.to_string())
        })
        .collect()
}

/// The modules lib.rs declares with `mod` (`pub mod x;`).
fn declared_mods(lib: &str) -> Vec<String> {
    lib.lines()
        .filter_map(|l| l.trim().strip_prefix("pub mod ").or_else(|| l.trim().strip_prefix("mod ")))
        .filter_map(|r| r.strip_suffix(';'))
        .map(str::to_string)
        .collect()
}

/// Source with comments, string and char literals blanked out (so braces and paths in them do
/// not count), lines kept.
fn code(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(b.len());
    let mut i = 0;
    let blank = |out: &mut String, s: &[u8]| {
        for &c in s {
            out.push(if c == b'\n' { '\n' } else { ' ' });
        }
    };
    while i < b.len() {
        let rest = &b[i..];
        if rest.starts_with(b"//") {
            let end = rest.iter().position(|&c| c == b'\n').unwrap_or(rest.len());
            blank(&mut out, &rest[..end]);
            i += end;
        } else if rest.starts_with(b"/*") {
            let end = text[i + 2..].find("*/").map_or(rest.len(), |e| e + 4);
            blank(&mut out, &rest[..end]);
            i += end;
        } else if rest[0] == b'r' && (rest.starts_with(b"r\"") || rest.starts_with(b"r#")) && !prev_ident(b, i) {
            let hashes = rest[1..].iter().take_while(|&&c| c == b'#').count();
            if rest.get(1 + hashes) != Some(&b'"') {
                out.push('r');
                i += 1;
                continue;
            }
            let close: Vec<u8> = std::iter::once(b'"').chain(std::iter::repeat_n(b'#', hashes)).collect();
            let body = 2 + hashes;
            let end = rest[body..]
                .windows(close.len())
                .position(|w| w == close.as_slice())
                .map_or(rest.len(), |e| body + e + close.len());
            blank(&mut out, &rest[..end]);
            i += end;
        } else if rest[0] == b'"' {
            let mut j = 1;
            while j < rest.len() && rest[j] != b'"' {
                j += if rest[j] == b'\\' { 2 } else { 1 };
            }
            let end = (j + 1).min(rest.len());
            blank(&mut out, &rest[..end]);
            i += end;
        } else if rest[0] == b'\'' {
            // A char literal ('x', '\n', '\u{7b}'), not a lifetime ('a).
            let len = if rest.get(1) == Some(&b'\\') {
                rest[2..].iter().position(|&c| c == b'\'').map(|p| p + 3)
            } else {
                let ch = text[i + 1..].chars().next().map_or(1, char::len_utf8);
                (rest.get(1 + ch) == Some(&b'\'')).then_some(ch + 2)
            };
            match len {
                Some(n) => {
                    blank(&mut out, &rest[..n]);
                    i += n;
                }
                None => {
                    out.push('\'');
                    i += 1;
                }
            }
        } else {
            let ch = text[i..].chars().next().unwrap();
            out.push(ch);
            i += ch.len_utf8();
        }
    }
    out
}

fn prev_ident(b: &[u8], i: usize) -> bool {
    i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_')
}

fn ident_at(s: &str) -> &str {
    let end = s.find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(s.len());
    &s[..end]
}

/// The first segments of a use-tree group's items: `a, b::{c, d}, e::f` gives a, b, e.
fn group_heads(group: &str) -> Vec<String> {
    let (mut depth, mut start, mut heads) = (0, 0, Vec::new());
    for (k, c) in group.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                heads.push(ident_at(group[start..k].trim()).to_string());
                start = k + 1;
            }
            _ => {}
        }
    }
    heads.push(ident_at(group[start..].trim()).to_string());
    heads.into_iter().filter(|h| !h.is_empty()).collect()
}

/// The braced group starting at `s[0] == '{'`, without its braces.
fn group(s: &str) -> &str {
    let mut depth = 0;
    for (k, c) in s.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => {
                depth -= 1;
                if depth == 0 {
                    return &s[1..k];
                }
            }
            _ => {}
        }
    }
    &s[1..]
}

/// Every reference from this file to another top-level module: (line, module, the path as written).
fn references(file: &Path, text: &str, modules: &[String]) -> Vec<(usize, String, String)> {
    let rel = file.strip_prefix(src()).unwrap();
    // The file's module path below the crate root: src/a.rs and src/a/mod.rs are [a], src/a/b.rs [a, b].
    let mut path: Vec<String> = rel.iter().map(|c| c.to_string_lossy().trim_end_matches(".rs").to_string()).collect();
    if path.last().is_some_and(|l| l == "mod") {
        path.pop();
    }
    let code = code(text);
    let line_of = |at: usize| code[..at].matches('\n').count() + 1;
    // Inline modules (`mod tests { … }`) add a level for `super`: (brace depth they open at, name).
    let mut inline: Vec<(usize, String)> = Vec::new();
    let mut depth = 0usize;
    let mut out = Vec::new();
    let bytes = code.as_bytes();
    let mut i = 0;
    while i < code.len() {
        let rest = &code[i..];
        let boundary = !prev_ident(bytes, i);
        if rest.starts_with('{') {
            depth += 1;
        } else if rest.starts_with('}') {
            depth -= 1;
            if inline.last().is_some_and(|&(d, _)| d == depth) {
                inline.pop();
            }
        } else if boundary && rest.starts_with("mod ") {
            let name = ident_at(rest[4..].trim_start());
            let after = rest[4..].trim_start()[name.len()..].trim_start();
            if after.starts_with('{') {
                inline.push((depth, name.to_string()));
            }
        } else if boundary && (rest.starts_with("crate::") || rest.starts_with("super::")) {
            // Resolve to a path from the crate root.
            let mut here: Vec<String> = path.iter().cloned().chain(inline.iter().map(|(_, n)| n.clone())).collect();
            let mut tail = rest;
            if tail.starts_with("crate::") {
                here.clear();
                tail = &tail["crate::".len()..];
            } else {
                while let Some(t) = tail.strip_prefix("super::") {
                    here.pop();
                    tail = t.trim_start();
                }
            }
            if here.is_empty() {
                let heads =
                    if tail.starts_with('{') { group_heads(group(tail)) } else { vec![ident_at(tail).to_string()] };
                let written = &rest[..rest.find([';', '\n']).unwrap_or(rest.len())];
                for h in heads {
                    if modules.contains(&h) && h != path[0] {
                        out.push((line_of(i), h, written.trim().to_string()));
                    }
                }
            }
            i += rest.len() - tail.len();
            continue;
        }
        i += rest.chars().next().unwrap().len_utf8();
    }
    out
}

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn every_reference_between_top_level_modules_goes_up_the_declared_order() {
    let lib = std::fs::read_to_string(src().join("lib.rs")).unwrap();
    let order = declared(&lib);
    let mut mods = declared_mods(&lib);
    mods.sort();
    let mut listed = order.clone();
    listed.sort();
    assert_eq!(listed, mods, "lib.rs's list of layers must name every module it declares, once");
    let rank: BTreeMap<&str, usize> = order.iter().enumerate().map(|(k, m)| (m.as_str(), k)).collect();
    let mut files = Vec::new();
    sources(&src(), &mut files);
    files.sort();
    let (mut broken, mut count) = (Vec::new(), 0);
    for f in &files {
        let rel = f.strip_prefix(src()).unwrap();
        let top = rel.iter().next().unwrap().to_string_lossy().trim_end_matches(".rs").to_string();
        if top == "lib" || top == "main" {
            continue;
        }
        assert!(rank.contains_key(top.as_str()), "{} is in no declared module", rel.display());
        let text = std::fs::read_to_string(f).unwrap();
        for (line, to, written) in references(f, &text, &order) {
            count += 1;
            if rank[to.as_str()] > rank[top.as_str()] {
                broken.push(format!(
                    "src/{}:{line}: `{written}`: {top} (layer {}) uses {to} (layer {})",
                    rel.display(),
                    rank[top.as_str()] + 1,
                    rank[to.as_str()] + 1
                ));
            }
        }
    }
    // The parser finds references at all (a parser that finds none passes everything).
    assert!(count > 100, "only {count} references between modules found: is the parser reading the sources?");
    assert!(broken.is_empty(), "{} references go down the declared order:\n{}", broken.len(), broken.join("\n"));
}

#[test]
fn the_reference_parser_reads_groups_super_and_skips_comments_and_strings() {
    let mods: Vec<String> = ["a", "b", "c", "d"].map(String::from).to_vec();
    let f = src().join("a").join("x.rs");
    let text = "use crate::{b::{One, Two}, c};\n// crate::d in a comment\nlet s = \"crate::d\"; let c = '{';\n\
                fn f() { super::super::d::g(); super::y::h(); }\nmod tests { use super::super::super::b; }\n";
    let found: Vec<(usize, String)> = references(&f, text, &mods).into_iter().map(|(l, m, _)| (l, m)).collect();
    assert_eq!(found, vec![(1, "b".into()), (1, "c".into()), (4, "d".into()), (5, "b".into())]);
}
