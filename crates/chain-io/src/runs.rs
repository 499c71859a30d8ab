//! Runs of identical records: how `chain.run` lists N grains and N + 1
//! contacts in O(distinct records) rather than O(N).
//!
//! A record stands for `count` positions (grains or contacts) from its
//! first one on, `stride` apart: positions `first`, `first + stride`, …,
//! `first + (count − 1)·stride`.
//!
//! * `stride` 1 (the default, and all files written before strides): a
//!   contiguous run of `count` identical grains or contacts.
//! * `stride` s > 1: one of a *block* of s consecutive records with first
//!   positions g, g+1, …, g+s−1, all of stride s and the same count c, which
//!   together cover positions g … g + s·c − 1 exactly: a pattern of s
//!   positions repeated c times. An alternating chain (R₁, R₂, R₁, …) is one
//!   block of two grain records whatever its N.
//!
//! The records are listed in order of their first position; contiguous runs
//! and blocks follow each other and cover every position exactly once
//! ([`covered`] checks it). That layout makes [`find`] a binary search and
//! [`expand`] one pass. [`compact`] writes the shortest such list greedily.

use std::collections::HashMap;
use std::hash::Hash;

/// The longest pattern [`compact`] looks for, in positions: a chain whose
/// shortest period is longer keeps one record per run of identical grains.
/// Finding the periods costs O(`MAX_PERIOD` · N) comparisons of small
/// integers at worst (a chain with no short period), a few seconds at
/// chain-sim's largest N.
pub const MAX_PERIOD: usize = 256;

/// What [`covered`], [`find`], [`expand`] and [`compact`] need of a record.
pub trait Run {
    /// The first position (1-based grain, 0-based contact).
    fn first(&self) -> u64;
    /// The number of positions it stands for.
    fn count(&self) -> u64;
    /// The distance between them.
    fn stride(&self) -> u64;
    /// The same record moved to stand for `count` positions from `first`,
    /// `stride` apart.
    fn placed(&self, first: u32, count: u32, stride: u32) -> Self;
}

/// Checks that `runs` cover the positions from `start` on exactly once,
/// in the layout of the module docs, and returns the position after the
/// last one covered. `what` names the positions (`grain`, `contact`) in
/// the messages.
pub fn covered<T: Run>(runs: &[T], start: u64, what: &str) -> Result<u64, String> {
    let mut next = start;
    let mut at = 0;
    while at < runs.len() {
        let r = &runs[at];
        let (first, count, stride) = (r.first(), r.count(), r.stride());
        if count == 0 || stride == 0 {
            return Err(format!(
                "{what}s: the record of {what} {first} has count {count} and stride {stride}; \
                 both must be ≥ 1"
            ));
        }
        if first > next {
            let missing = if first - 1 == next {
                format!("{what} {next} is")
            } else {
                format!("{what}s {next}..={} are", first - 1)
            };
            return Err(format!(
                "{what}s: {missing} not listed (the next record starts at {what} {first})"
            ));
        }
        if first < next {
            return Err(format!(
                "{what}s: {what} {first} is listed twice (the records before it cover {what}s \
                 up to {})",
                next - 1
            ));
        }
        if stride == 1 {
            next += count;
            at += 1;
            continue;
        }
        // A block: `stride` records for next, next+1, …, each `count` long.
        for j in 0..stride {
            let ok = runs.get(at + j as usize).is_some_and(|b| {
                b.first() == next + j && b.count() == count && b.stride() == stride
            });
            if !ok {
                return Err(format!(
                    "{what}s: a record of stride {stride} at {what} {next} starts a block of \
                     {stride} records for {what}s {next}..{}, each of stride {stride} and count \
                     {count}; record {} of the block is not",
                    next + stride - 1,
                    j + 1
                ));
            }
        }
        next += stride * count;
        at += stride as usize;
    }
    Ok(next)
}

/// The record standing for position `i` in runs laid out as [`covered`]
/// checks, by binary search; `None` when no record covers `i` (or the
/// layout is not that).
pub fn find<T: Run>(runs: &[T], i: u64) -> Option<&T> {
    let at = runs.partition_point(|r| r.first() <= i).checked_sub(1)?;
    let r = &runs[at];
    let s = r.stride().max(1);
    // The last record starting at or before `i` is `i`'s own, or, inside a
    // block, the block's last record (first position g + s − 1).
    let found = if s == 1 || r.first() == i {
        r
    } else {
        let g = r.first().checked_sub(s - 1)?;
        let offset = i.checked_sub(g)? % s;
        runs.get((at + offset as usize).checked_sub(s as usize - 1)?)?
    };
    let (first, stride) = (found.first(), found.stride().max(1));
    (first <= i && (i - first).is_multiple_of(stride) && (i - first) / stride < found.count())
        .then_some(found)
}

/// One value per position from `start` on, `value` of the record standing
/// for it: Σ count values (positions past them, in a list [`covered`]
/// would refuse, are left out).
pub fn expand<T: Run, V: Clone>(runs: &[T], start: u64, value: impl Fn(&T) -> V) -> Vec<V> {
    let len: u64 = runs.iter().map(Run::count).sum();
    let Some(head) = runs.first() else {
        return Vec::new();
    };
    let mut out = vec![value(head); len as usize];
    for r in runs {
        let v = value(r);
        let stride = r.stride().max(1);
        for k in 0..r.count() {
            let Some(p) = (r.first() + k * stride).checked_sub(start) else {
                continue;
            };
            if let Some(slot) = out.get_mut(p as usize) {
                *slot = v.clone();
            }
        }
    }
    out
}

/// The same positions as the contiguous runs `runs` (stride 1, in order,
/// as chain-sim builds them), in the fewest records a greedy pass finds.
///
/// From the first position not yet written, for each period p in
/// 1..=[`MAX_PERIOD`] the sequence is repeated whole c_p times from there
/// (c₁ is the run of identical positions); the period whose records stand
/// for the most positions each (largest c_p, the shorter period on a tie;
/// p > 1 needs c_p ≥ 2) is written — one record of `count` c₁ for p = 1, a
/// block of p records of stride p and count c_p otherwise — and the pass
/// goes on after it. A chain without a repeated pattern therefore keeps
/// exactly its runs (so records of chains without one, the paper's, are
/// unchanged); an alternating one becomes one block.
///
/// `key` says which records are identical (all but the position fields).
pub fn compact<T, K>(runs: &[T], key: impl Fn(&T) -> K) -> Vec<T>
where
    T: Run + Clone,
    K: Hash + Eq,
{
    // Fewer than four runs hold no pattern repeated twice that a run
    // would not write as well.
    let contiguous = runs.iter().all(|r| r.stride() == 1)
        && runs
            .windows(2)
            .all(|w| w[0].first() + w[0].count() == w[1].first());
    if runs.len() < 4 || !contiguous {
        return runs.to_vec();
    }
    let start = runs[0].first();
    // Positions as small integers: the index of the first identical run.
    let mut seen: HashMap<K, u32> = HashMap::new();
    let id_of_run: Vec<u32> = runs
        .iter()
        .enumerate()
        .map(|(i, r)| *seen.entry(key(r)).or_insert(i as u32))
        .collect();
    drop(seen);
    let ids: Vec<u32> = runs
        .iter()
        .zip(&id_of_run)
        .flat_map(|(r, &id)| std::iter::repeat_n(id, r.count() as usize))
        .collect();
    let n = ids.len();
    // mismatch[p]: the first j ≥ i with j + p ≥ n or ids[j] ≠ ids[j + p];
    // it only moves forward as i does, so each period costs O(n) in all.
    let mut mismatch = vec![0usize; MAX_PERIOD + 1];
    let mut out = Vec::new();
    let mut i = 0usize;
    while i < n {
        let left = n - i;
        let (mut best_p, mut best_c) = (1usize, 0usize);
        for p in 1..=MAX_PERIOD.min(left) {
            // Even a sequence p-periodic to the end cannot beat best_c.
            if left / p <= best_c {
                break;
            }
            let m = &mut mismatch[p];
            *m = (*m).max(i);
            while *m + p < n && ids[*m] == ids[*m + p] {
                *m += 1;
            }
            let length = (*m + p - i).min(left);
            let c = length / p;
            if c > best_c && (p == 1 || c >= 2) {
                (best_p, best_c) = (p, c);
            }
        }
        let rec = |j: usize| {
            let at = runs.partition_point(|r| r.first() <= start + j as u64) - 1;
            &runs[at]
        };
        if best_p == 1 {
            out.push(rec(i).placed((start + i as u64) as u32, best_c as u32, 1));
        } else {
            for j in 0..best_p {
                out.push(rec(i + j).placed(
                    (start + (i + j) as u64) as u32,
                    best_c as u32,
                    best_p as u32,
                ));
            }
        }
        i += best_p * best_c;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A record of one letter at `first`.
    #[derive(Debug, Clone, PartialEq)]
    struct R(char, u64, u64, u64);

    impl Run for R {
        fn first(&self) -> u64 {
            self.1
        }
        fn count(&self) -> u64 {
            self.2
        }
        fn stride(&self) -> u64 {
            self.3
        }
        fn placed(&self, first: u32, count: u32, stride: u32) -> Self {
            R(self.0, first.into(), count.into(), stride.into())
        }
    }

    /// Contiguous runs of the letters of `s`, from position 1.
    fn runs(s: &str) -> Vec<R> {
        let mut out: Vec<R> = Vec::new();
        for (i, c) in s.chars().enumerate() {
            match out.last_mut() {
                Some(last) if last.0 == c => last.2 += 1,
                _ => out.push(R(c, i as u64 + 1, 1, 1)),
            }
        }
        out
    }

    fn letters(rs: &[R]) -> String {
        expand(rs, 1, |r| r.0).into_iter().collect()
    }

    #[test]
    fn compact_finds_patterns_and_keeps_plain_runs() {
        for (s, records) in [
            ("A", 1),
            ("AAAAAAAA", 1),
            ("AAAABBBBBBBBAAAA", 3),
            ("ABABABABAB", 2),
            ("ABABABABA", 3),
            ("ABCABCABCABCAB", 5),
            ("AABAABAABAAB", 3),
            ("AAAAABABABABABBBBBB", 4),
            ("ABCD", 4),
        ] {
            let rs = runs(s);
            let packed = compact(&rs, |r| r.0);
            assert_eq!(packed.len(), records, "{s}: {packed:?}");
            assert_eq!(letters(&packed), s);
            assert_eq!(covered(&packed, 1, "grain"), Ok(s.len() as u64 + 1), "{s}");
            for (i, c) in s.chars().enumerate() {
                assert_eq!(find(&packed, i as u64 + 1).map(|r| r.0), Some(c), "{s} {i}");
            }
            assert_eq!(find(&packed, 0), None);
            assert_eq!(find(&packed, s.len() as u64 + 1), None);
        }
        // Without a pattern the runs are the runs.
        let rs = runs("AAAABBBBBBBBAAAACC");
        assert_eq!(compact(&rs, |r| r.0), rs);
    }

    #[test]
    fn an_alternating_million_is_two_records() {
        let rs: Vec<R> = (0..1_000_000u64)
            .map(|i| R(if i % 2 == 0 { 'A' } else { 'B' }, i + 1, 1, 1))
            .collect();
        let packed = compact(&rs, |r| r.0);
        assert_eq!(packed, vec![R('A', 1, 500_000, 2), R('B', 2, 500_000, 2)]);
        assert_eq!(find(&packed, 999_999).map(|r| r.0), Some('A'));
        assert_eq!(find(&packed, 1_000_000).map(|r| r.0), Some('B'));
    }

    #[test]
    fn covered_refuses_gaps_overlaps_and_broken_blocks() {
        let cases = [
            (
                vec![R('A', 1, 2, 1), R('B', 4, 1, 1)],
                "grain 3 is not listed",
            ),
            (
                vec![R('A', 1, 2, 1), R('B', 2, 1, 1)],
                "grain 2 is listed twice",
            ),
            (vec![R('A', 2, 2, 1)], "grain 1 is not listed"),
            (vec![R('A', 4, 2, 1)], "grains 1..=3 are not listed"),
            (vec![R('A', 1, 0, 1)], "count 0 and stride 1"),
            (vec![R('A', 1, 2, 0)], "count 2 and stride 0"),
            (
                vec![R('A', 1, 3, 2), R('B', 2, 2, 2)],
                "record 2 of the block is not",
            ),
            (vec![R('A', 1, 3, 2)], "record 2 of the block is not"),
            (
                vec![R('A', 1, 3, 2), R('B', 3, 3, 2)],
                "record 2 of the block is not",
            ),
        ];
        for (rs, what) in cases {
            let err = covered(&rs, 1, "grain").unwrap_err();
            assert!(err.contains(what), "{rs:?}: {err}");
            assert!(err.chars().count() <= 200, "{err}");
        }
        let ok = [R('A', 1, 3, 2), R('B', 2, 3, 2), R('C', 7, 1, 1)];
        assert_eq!(covered(&ok, 1, "grain"), Ok(8));
        assert_eq!(letters(&ok), "ABABABC");
    }
}
