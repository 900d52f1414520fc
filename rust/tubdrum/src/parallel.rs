//! Work split into chunks, shared by the calling thread and the rayon pool.
//!
//! A sub-millisecond batch (10⁴ steady-state speeds take ~0.6 ms on one core) is dominated by
//! thread wake-ups when it is handed to the pool and the caller sleeps on a latch: a parked
//! worker is woken, then the caller again at the end, each tens to hundreds of µs on a virtual
//! machine. Here the caller claims chunks itself from a shared counter while the pool's workers
//! join as they wake, so a late worker costs at most its share and a batch never waits for one
//! that has not started. Each chunk is processed exactly once, by whichever thread claims it, and
//! its result depends only on the chunk, so the output is the same bit for bit as a serial loop.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Calls `work(chunk)` once for every item of `chunks`, on the calling thread and up to
/// `rayon::current_num_threads() − 1` pool workers, and returns the results in the order of
/// `chunks`.
///
/// With one pool thread, or one chunk, everything runs on the caller, in order.
pub fn map_chunks<C, R, F>(chunks: Vec<C>, work: F) -> Vec<R>
where
    C: Send,
    R: Send,
    F: Fn(C) -> R + Sync,
{
    let n = chunks.len();
    let helpers = rayon::current_num_threads()
        .saturating_sub(1)
        .min(n.saturating_sub(1));
    if helpers == 0 {
        return chunks.into_iter().map(work).collect();
    }
    // one slot per chunk: taken by the thread that claims its index (uncontended locks)
    let slots: Vec<Mutex<Option<C>>> = chunks.into_iter().map(|c| Mutex::new(Some(c))).collect();
    let results: Vec<Mutex<Option<R>>> = (0..n).map(|_| Mutex::new(None)).collect();
    let next = AtomicUsize::new(0);
    let drain = || loop {
        let i = next.fetch_add(1, Ordering::Relaxed);
        let Some(slot) = slots.get(i) else { break };
        let chunk = slot.lock().map_or(None, |mut s| s.take());
        if let (Some(c), Some(cell)) = (chunk, results.get(i)) {
            let r = work(c);
            if let Ok(mut cell) = cell.lock() {
                *cell = Some(r);
            }
        }
    };
    rayon::in_place_scope(|s| {
        for _ in 0..helpers {
            s.spawn(|_| drain());
        }
        drain();
    });
    // every slot is filled: a panic in `work` re-raises from the scope before this line
    results
        .into_iter()
        .filter_map(|m| m.into_inner().ok().flatten())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::map_chunks;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// Every chunk is processed exactly once and the results come back in the chunks' order,
    /// whichever thread took each (a pool of 2 on this machine, and of 1: the serial path).
    #[test]
    fn each_chunk_once_in_order() {
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            for n in [0usize, 1, 2, 7, 100] {
                let calls = AtomicUsize::new(0);
                let data: Vec<u64> = (0..n as u64 * 10).collect();
                let chunks: Vec<&[u64]> = data.chunks(10).collect();
                let out = pool.install(|| {
                    map_chunks(chunks, |c| {
                        calls.fetch_add(1, Ordering::Relaxed);
                        c.iter().sum::<u64>()
                    })
                });
                let serial: Vec<u64> = data.chunks(10).map(|c| c.iter().sum()).collect();
                assert_eq!(out, serial, "{threads} threads, {n} chunks");
                assert_eq!(calls.load(Ordering::Relaxed), n);
            }
        }
    }

    /// Mutable chunks: each is written by exactly one thread (the layout the solvers use).
    #[test]
    fn writes_disjoint_mutable_chunks() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let mut out = vec![0usize; 1000];
        let chunks: Vec<(usize, &mut [usize])> = out.chunks_mut(64).enumerate().collect();
        pool.install(|| {
            map_chunks(chunks, |(k, c)| {
                for (i, v) in c.iter_mut().enumerate() {
                    *v = 64 * k + i;
                }
            })
        });
        assert!(out.iter().enumerate().all(|(i, &v)| i == v));
    }
}
