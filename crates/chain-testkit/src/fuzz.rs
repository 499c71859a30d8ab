//! The fuzz harness every input surface uses: proptest-generated (and
//! mutated) inputs, a bounded number of cases, and a deadline per case so
//! that a hang fails the test instead of stalling CI.
//!
//! * [`cases`]: how many cases a surface runs — `CHAIN_FUZZ_CASES` (CI's
//!   fuzz step sets 10 000), else 256 for an ordinary `cargo test`.
//! * [`config`]: a `ProptestConfig` with that many cases and no failure
//!   persistence files written into the source tree. Its seed is proptest's
//!   `PROPTEST_RNG_SEED`, which `make fuzz` fixes (FUZZ_SEED) so that CI
//!   runs the cases a change was checked with; unset, it is random.
//! * [`within`]: runs one case on a thread and fails if it takes longer
//!   than the deadline (a hang) or panics (a panic is a bug: bad input must
//!   be an error).
//! * [`mutate`]: byte-level mutations of a valid input (bit flips,
//!   truncation, splices, overwrites with interesting bytes).
//! * [`json_edits`] and [`apply_edit`]: edits of a JSON document as values
//!   (extremes, nulls, wrong types, removed keys, arrays cut or grown).
//!
//! ```no_run
//! use chain_testkit::fuzz;
//! use proptest::prelude::*;
//!
//! proptest! {
//!     #![proptest_config(fuzz::config())]
//!     #[test]
//!     fn parser_never_panics(text in ".{0,200}") {
//!         fuzz::within(std::time::Duration::from_secs(5), move || {
//!             let _ = text.parse::<f64>();
//!         });
//!     }
//! }
//! ```

use std::sync::mpsc;
use std::time::Duration;

pub use proptest;
use proptest::test_runner::{Config, FileFailurePersistence};

/// Cases per surface: `CHAIN_FUZZ_CASES`, else 256.
pub fn cases() -> u32 {
    std::env::var("CHAIN_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .filter(|&n: &u32| n > 0)
        .unwrap_or(256)
}

/// A proptest configuration with [`cases`] cases, no persistence files.
pub fn config() -> Config {
    Config {
        cases: cases(),
        failure_persistence: Some(Box::new(FileFailurePersistence::Off)),
        ..Config::default()
    }
}

/// Runs `f` on its own thread; panics (failing the case) if `f` panics or
/// does not return within `deadline`.
#[track_caller]
pub fn within<F: FnOnce() + Send + 'static>(deadline: Duration, f: F) {
    let (tx, rx) = mpsc::channel();
    let handle = std::thread::spawn(move || {
        f();
        let _ = tx.send(());
    });
    match rx.recv_timeout(deadline) {
        Ok(()) => {
            handle.join().expect("joined");
        }
        Err(mpsc::RecvTimeoutError::Timeout) => {
            panic!("a fuzz case did not finish within {deadline:?}: a hang")
        }
        Err(mpsc::RecvTimeoutError::Disconnected) => {
            // The thread ended without sending: it panicked.
            let err = handle.join().expect_err("the case panicked");
            let msg = err
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| err.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            panic!("a fuzz case panicked (bad input must be an error): {msg}");
        }
    }
}

/// One byte-level mutation of an input.
#[derive(Debug, Clone)]
pub enum Mutation {
    /// Flip bit `bit` of the byte at `at` (positions wrap around the input).
    FlipBit { at: usize, bit: u8 },
    /// Keep only the first `len` bytes.
    Truncate { len: usize },
    /// Overwrite the bytes at `at` with `bytes`.
    Overwrite { at: usize, bytes: Vec<u8> },
    /// Insert `bytes` at `at`.
    Insert { at: usize, bytes: Vec<u8> },
    /// Copy `len` bytes from `from` to `to`.
    Splice { from: usize, to: usize, len: usize },
}

/// Applies `mutations` to a copy of `input`.
pub fn mutate(input: &[u8], mutations: &[Mutation]) -> Vec<u8> {
    let mut out = input.to_vec();
    for m in mutations {
        let n = out.len().max(1);
        match m {
            Mutation::FlipBit { at, bit } => {
                if !out.is_empty() {
                    out[at % n] ^= 1 << (bit % 8);
                }
            }
            Mutation::Truncate { len } => out.truncate(len % (out.len() + 1)),
            Mutation::Overwrite { at, bytes } => {
                for (i, b) in bytes.iter().enumerate() {
                    if !out.is_empty() {
                        let k = (at + i) % n;
                        out[k] = *b;
                    }
                }
            }
            Mutation::Insert { at, bytes } => {
                let at = at % (out.len() + 1);
                out.splice(at..at, bytes.iter().copied());
            }
            Mutation::Splice { from, to, len } => {
                if !out.is_empty() {
                    let from = from % n;
                    let len = (*len).min(out.len() - from);
                    let chunk = out[from..from + len].to_vec();
                    let to = to % (out.len() + 1);
                    out.splice(to..to, chunk);
                }
            }
        }
    }
    out
}

/// A proptest strategy for 1 to `most` mutations of an input of about
/// `size` bytes, biased towards bytes that break parsers (0, 0xff, quotes,
/// braces, digits, `-`, `e`).
pub fn mutations(
    size: usize,
    most: usize,
) -> impl proptest::strategy::Strategy<Value = Vec<Mutation>> {
    use proptest::prelude::*;
    let size = size.max(1);
    let interesting = prop_oneof![
        Just(0u8),
        Just(0xff),
        Just(b'"'),
        Just(b'{'),
        Just(b'}'),
        Just(b'['),
        Just(b','),
        Just(b'-'),
        Just(b'e'),
        Just(b'9'),
        any::<u8>(),
    ];
    let bytes = proptest::collection::vec(interesting, 1..8);
    let one = prop_oneof![
        (0..size, 0u8..8).prop_map(|(at, bit)| Mutation::FlipBit { at, bit }),
        (0..size).prop_map(|len| Mutation::Truncate { len }),
        (0..size, bytes.clone()).prop_map(|(at, bytes)| Mutation::Overwrite { at, bytes }),
        (0..size, bytes).prop_map(|(at, bytes)| Mutation::Insert { at, bytes }),
        (0..size, 0..size, 1..64usize).prop_map(|(from, to, len)| Mutation::Splice {
            from,
            to,
            len
        }),
    ];
    proptest::collection::vec(one, 1..=most.max(1))
}

// JSON documents (run descriptions, `chain.run`, fit results) edited as
// values, which reaches deeper than byte mutations of their text.

/// One edit of a JSON document.
#[derive(Debug, Clone)]
pub enum JsonEdit {
    /// Replace the `at`-th node (in document order) by `value`.
    Replace { at: usize, value: serde_json::Value },
    /// Remove the `at`-th node from its parent.
    Remove { at: usize },
    /// Cut the `at`-th array to `len` items, or grow it by repeating its last.
    Resize { at: usize, len: usize },
}

fn nodes(v: &serde_json::Value, path: Vec<String>, out: &mut Vec<Vec<String>>) {
    out.push(path.clone());
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let mut p = path.clone();
                p.push(k.clone());
                nodes(x, p, out);
            }
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                let mut p = path.clone();
                p.push(i.to_string());
                nodes(x, p, out);
            }
        }
        _ => {}
    }
}

fn node_mut<'a>(
    v: &'a mut serde_json::Value,
    path: &[String],
) -> Option<&'a mut serde_json::Value> {
    let mut cur = v;
    for p in path {
        cur = match cur {
            serde_json::Value::Object(m) => m.get_mut(p)?,
            serde_json::Value::Array(a) => a.get_mut(p.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    Some(cur)
}

pub fn apply_edit(doc: &mut serde_json::Value, edit: &JsonEdit) {
    let mut all = Vec::new();
    nodes(doc, Vec::new(), &mut all);
    let pick = |at: usize| all[at % all.len()].clone();
    match edit {
        JsonEdit::Replace { at, value } => {
            if let Some(n) = node_mut(doc, &pick(*at)) {
                *n = value.clone();
            }
        }
        JsonEdit::Remove { at } => {
            let path = pick(*at);
            if let Some((last, parent)) = path.split_last()
                && let Some(p) = node_mut(doc, parent)
            {
                match p {
                    serde_json::Value::Object(m) => {
                        m.remove(last);
                    }
                    serde_json::Value::Array(a) => {
                        if let Ok(i) = last.parse::<usize>()
                            && i < a.len()
                        {
                            a.remove(i);
                        }
                    }
                    _ => {}
                }
            }
        }
        JsonEdit::Resize { at, len } => {
            // The nearest array at or above the node.
            let mut path = pick(*at);
            loop {
                if let Some(serde_json::Value::Array(a)) = node_mut(doc, &path) {
                    let len = len % (a.len() + 4);
                    if len <= a.len() {
                        a.truncate(len);
                    } else if let Some(last) = a.last().cloned() {
                        a.resize(len, last);
                    }
                    break;
                }
                if path.pop().is_none() {
                    break;
                }
            }
        }
    }
}

/// Values that break arithmetic and parsers.
pub fn nasty_value() -> impl proptest::strategy::Strategy<Value = serde_json::Value> {
    use proptest::prelude::*;
    use serde_json::{Value, json};
    prop_oneof![
        Just(json!(0)),
        Just(json!(-1)),
        Just(json!(0.0)),
        Just(json!(-0.5)),
        Just(json!(1e308)),
        Just(json!(-1e308)),
        Just(json!(5e-324)),
        Just(json!(1e-300)),
        Just(json!(4294967297u64)),
        Just(json!(u64::MAX)),
        Just(json!(i64::MIN)),
        Just(Value::Null),
        Just(json!(true)),
        Just(json!("")),
        Just(json!("x")),
        Just(json!([])),
        Just(json!({})),
        Just(json!([1, 2, 3])),
        any::<f64>()
            .prop_filter("finite", |x| x.is_finite())
            .prop_map(|x| json!(x)),
        any::<i32>().prop_map(|x| json!(x)),
    ]
}

/// A strategy for 1 to `most` edits of a JSON document: values replaced by
/// [`nasty_value`]s (4 in 7), nodes removed (1 in 7), arrays cut or grown
/// (2 in 7, e.g. a contact list one short).
pub fn json_edits(most: usize) -> impl proptest::strategy::Strategy<Value = Vec<JsonEdit>> {
    use proptest::prelude::*;
    let edit = prop_oneof![
        4 => (any::<usize>(), nasty_value()).prop_map(|(at, value)| JsonEdit::Replace { at, value }),
        1 => any::<usize>().prop_map(|at| JsonEdit::Remove { at }),
        2 => (any::<usize>(), any::<usize>()).prop_map(|(at, len)| JsonEdit::Resize { at, len }),
    ];
    proptest::collection::vec(edit, 1..=most.max(1))
}

/// [`nasty_value`]s (6 in 7) and numbers a record must never hold
/// (1 in 7): NaN and infinities as strings, an out-of-range literal, −0,
/// the largest double.
pub fn record_value() -> impl proptest::strategy::Strategy<Value = serde_json::Value> {
    use proptest::prelude::*;
    use serde_json::json;
    prop_oneof![
        6 => nasty_value(),
        1 => prop_oneof![
            Just(json!("NaN")),
            Just(json!("inf")),
            Just(json!("-Infinity")),
            Just(json!("1e999")),
            Just(json!(-0.0)),
            Just(json!(f64::MAX)),
        ],
    ]
}

/// 1 to 3 structural edits of an embedded run record: values replaced by
/// [`record_value`]s, members removed, arrays emptied, cut or grown.
pub fn record_edits() -> impl proptest::strategy::Strategy<Value = Vec<JsonEdit>> {
    use proptest::prelude::*;
    let edit = prop_oneof![
        4 => (any::<usize>(), record_value())
            .prop_map(|(at, value)| JsonEdit::Replace { at, value }),
        2 => any::<usize>().prop_map(|at| JsonEdit::Remove { at }),
        2 => (any::<usize>(), any::<usize>()).prop_map(|(at, len)| JsonEdit::Resize { at, len }),
        1 => any::<usize>().prop_map(|at| JsonEdit::Resize { at, len: 0 }),
    ];
    proptest::collection::vec(edit, 1..=3)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mutations_apply() {
        let m = mutate(
            b"abcd",
            &[
                Mutation::FlipBit { at: 0, bit: 0 },
                Mutation::Truncate { len: 3 },
            ],
        );
        assert_eq!(m, b"`bc");
        let m = mutate(
            b"abcd",
            &[Mutation::Splice {
                from: 0,
                to: 4,
                len: 2,
            }],
        );
        assert_eq!(m, b"abcdab");
        assert_eq!(mutate(b"", &[Mutation::FlipBit { at: 3, bit: 1 }]), b"");
    }

    #[test]
    fn json_edits_apply() {
        let mut doc = serde_json::json!({"a": [1, 2, 3], "b": {"c": 1.5}});
        // Nodes in order: root, a, a/0, a/1, a/2, b, b/c.
        apply_edit(&mut doc, &JsonEdit::Resize { at: 3, len: 1 });
        assert_eq!(doc["a"], serde_json::json!([1]));
        apply_edit(
            &mut doc,
            &JsonEdit::Replace {
                at: 4,
                value: serde_json::Value::Null,
            },
        );
        assert_eq!(doc["b"]["c"], serde_json::Value::Null);
        apply_edit(&mut doc, &JsonEdit::Remove { at: 3 });
        assert!(doc.get("b").is_none(), "{doc}");
    }

    #[test]
    #[should_panic(expected = "a hang")]
    fn a_hang_fails() {
        within(Duration::from_millis(50), || {
            std::thread::sleep(Duration::from_secs(2))
        });
    }

    #[test]
    #[should_panic(expected = "panicked")]
    fn a_panic_fails() {
        within(Duration::from_secs(5), || panic!("boom"));
    }
}
