//! Fork–join for independent pieces of one computation (two evaluators of one loop, the
//! entries of one compensator): rayon's work-stealing `join` natively, one after the other on
//! wasm32 (the browser build has no threads). The results do not depend on which thread ran
//! what: each piece is computed exactly as it would be alone.

/// `a` and `b` side by side (module docs).
pub fn join<A: Send, B: Send>(
    a: impl FnOnce() -> A + Send,
    b: impl FnOnce() -> B + Send,
) -> (A, B) {
    #[cfg(not(target_arch = "wasm32"))]
    {
        rayon::join(a, b)
    }
    #[cfg(target_arch = "wasm32")]
    {
        (a(), b())
    }
}

/// `items.iter().map(f)` with the items split in halves recursively by [`join`] (for a few
/// expensive items; the order is kept).
pub fn map<T: Sync, R: Send>(items: &[T], f: &(impl Fn(&T) -> R + Sync)) -> Vec<R> {
    map_in_runs(items, 1, f)
}

/// [`map`] over runs of at least `run` items (many cheap items: the samples of a frequency
/// sweep), split in halves while a half holds `run` or more.
pub fn map_in_runs<T: Sync, R: Send>(
    items: &[T],
    run: usize,
    f: &(impl Fn(&T) -> R + Sync),
) -> Vec<R> {
    if items.len() < 2 * run.max(1) {
        return items.iter().map(f).collect();
    }
    let (a, b) = items.split_at(items.len() / 2);
    let (mut ra, rb) = join(|| map_in_runs(a, run, f), || map_in_runs(b, run, f));
    ra.extend(rb);
    ra
}

/// The run length [`map_in_runs`] is given for frequency samples (an O(n) modal evaluation
/// each: long enough that a fork costs nothing beside it).
pub const SAMPLE_RUN: usize = 64;

#[cfg(test)]
mod tests {
    #[test]
    fn map_keeps_the_order() {
        let items: Vec<u64> = (0..37).collect();
        let out = super::map(&items, &|x| x * x + 1);
        let want: Vec<u64> = items.iter().map(|x| x * x + 1).collect();
        assert_eq!(out, want);
        assert!(super::map(&[] as &[u64], &|x| *x).is_empty());
        for run in [1, 5, 64, 100] {
            assert_eq!(super::map_in_runs(&items, run, &|x| x * x + 1), want);
        }
    }
}
