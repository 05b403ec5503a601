//! Structured mutations of text inputs (TOML, URDF, JSON) for the property tests: each takes a
//! valid document and changes one thing a careless or hostile author would: a number to a
//! special value, a line dropped or doubled, a key renamed, an array lengthened, the text cut
//! short or salted with markup. Deterministic in its arguments, so proptest can shrink them.
#![allow(dead_code)]

/// Values that break parsers and validators (TOML/JSON/XML spellings; not all valid in each).
pub const SPECIAL: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "+inf",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "0",
    "-0.0",
    "0.0",
    "1e-320",
    "5e-324",
    "1e12",
    "1e13",
    "-1",
    "-1e-9",
    "1e100",
    "9223372036854775807",
    "-9223372036854775808",
    "99999999999999999999",
    "\"x\"",
    "\"\"",
    "true",
    "[]",
    "[1, 2, 3, 4]",
    "[[1]]",
    "{a = 1}",
    "NaN",
    "Infinity",
    "null",
    "1e999",
    "0x10",
    "1_000",
    "\"../../x\"",
    "\"/abs/path\"",
    "\".\"",
    "2.5",
    "1e-7",
    "1e9",
];

/// Byte ranges of the number literals in `text` (digits with sign, point, exponent).
pub fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit() || (b[i] == b'-' && i + 1 < b.len() && b[i + 1].is_ascii_digit());
        let after_ident = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if starts && !after_ident {
            let s = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_digit() || matches!(b[i], b'.' | b'e' | b'E' | b'-' | b'+' | b'_')) {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

fn floor_char(text: &str, mut i: usize) -> usize {
    i = i.min(text.len());
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// Applies mutation `op` (taken modulo the number of kinds) with arguments `a`, `b`.
pub fn mutate(text: &str, op: u8, a: usize, b: usize) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let nl = lines.len().max(1);
    let join = |v: Vec<&str>| v.join("\n") + "\n";
    match op % 12 {
        // a number becomes a special value
        0..=2 => {
            let nums = numbers(text);
            if nums.is_empty() {
                return text.to_string();
            }
            let (s, e) = nums[a % nums.len()];
            format!("{}{}{}", &text[..s], SPECIAL[b % SPECIAL.len()], &text[e..])
        }
        // a line dropped
        3 => {
            let mut v = lines.clone();
            if !v.is_empty() {
                v.remove(a % nl);
            }
            join(v)
        }
        // a line doubled
        4 => {
            let mut v = lines.clone();
            if !v.is_empty() {
                let l = v[a % nl];
                v.insert(a % nl, l);
            }
            join(v)
        }
        // two lines swapped
        5 => {
            let mut v = lines.clone();
            if v.len() > 1 {
                v.swap(a % nl, b % nl);
            }
            join(v)
        }
        // the text cut short
        6 => text[..floor_char(text, a % (text.len() + 1))].to_string(),
        // markup salted in
        7 => {
            let junk =
                ["[", "]", "{", "}", "=", "\"", "<", ">", "/>", "</robot>", "<link>", "\n[[x]]\n", "\0", "é", "\\"];
            let at = floor_char(text, a % (text.len() + 1));
            format!("{}{}{}", &text[..at], junk[b % junk.len()], &text[at..])
        }
        // a number negated or scaled
        8 => {
            let nums = numbers(text);
            if nums.is_empty() {
                return text.to_string();
            }
            let (s, e) = nums[a % nums.len()];
            let x: f64 = text[s..e].replace('_', "").parse().unwrap_or(1.0);
            let y = [-x, 10.0 * x, 1e6 * x, x * 1e-6, x + 1.0, 0.5 * x][b % 6];
            format!("{}{:?}{}", &text[..s], y, &text[e..])
        }
        // an array gets an extra element
        9 => {
            let closes: Vec<usize> = text.match_indices(']').map(|(i, _)| i).filter(|&i| i > 0).collect();
            if closes.is_empty() {
                return text.to_string();
            }
            let at = closes[a % closes.len()];
            format!("{}, {}{}", &text[..at], SPECIAL[b % SPECIAL.len()], &text[at..])
        }
        // a key or attribute name changed
        10 => {
            let eqs: Vec<usize> = text.match_indices('=').map(|(i, _)| i).collect();
            if eqs.is_empty() {
                return text.to_string();
            }
            let at = eqs[a % eqs.len()];
            let names = ["x", "mass", "name", "value", "type", "link", "q", "__", "dt"];
            format!("{}{}{}", &text[..at], names[b % names.len()], &text[at..])
        }
        // a line repeated many times (duplicate keys, huge documents)
        _ => {
            let mut v = lines.clone();
            if !v.is_empty() {
                let l = v[a % nl];
                for _ in 0..(b % 50) {
                    v.insert(a % nl, l);
                }
            }
            join(v)
        }
    }
}
