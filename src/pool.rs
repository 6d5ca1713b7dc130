//! Jobs `0..count` over a few worker threads, their results taken in job order on the
//! calling thread: the batch's cycles, the strict drawn training set, a stored set's
//! frames. Whatever the number of workers, the caller sees the same results in the same
//! order, so outputs do not depend on it.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

/// What the taker of a result wants next.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    /// Go on handing out jobs.
    Continue,
    /// Hand out no more jobs; the results of those already begun are still taken, in
    /// order, so that the caller can account for all the work done.
    Stop,
}

/// Runs jobs `0..count` on `workers` threads and gives each result to `take` in job
/// order, as soon as all before it are taken; only the results that wait for an earlier
/// one are held.
///
/// Jobs are handed out one at a time, in order, to whichever worker is free. Each worker
/// makes its state with `init` on its first job and keeps it for the next (a renderer, a
/// cell). An error, of `init`, of a job or of `take`, stops the handing out at once; the
/// results of the jobs before it are still taken, then the error is returned (the first
/// in job order: every job before an erring one has been handed out, and finishes).
pub fn run_ordered<S, T, E>(
    count: usize,
    workers: usize,
    init: impl Fn() -> Result<S, E> + Sync,
    job: impl Fn(&mut S, usize) -> Result<T, E> + Sync,
    mut take: impl FnMut(usize, T) -> Result<Flow, E>,
) -> Result<(), E>
where
    T: Send,
    E: Send,
{
    let workers = workers.clamp(1, count.max(1));
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    std::thread::scope(|s| {
        let (tx, rx) = mpsc::sync_channel::<(usize, Result<T, E>)>(workers);
        for _ in 0..workers {
            let tx = tx.clone();
            let (next, stop, init, job) = (&next, &stop, &init, &job);
            s.spawn(move || {
                let mut state = None;
                while !stop.load(Ordering::SeqCst) {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    if i >= count {
                        break;
                    }
                    let result = match &mut state {
                        Some(st) => job(st, i),
                        None => init().and_then(|st| job(state.insert(st), i)),
                    };
                    if result.is_err() {
                        stop.store(true, Ordering::SeqCst);
                    }
                    if tx.send((i, result)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        let mut waiting = BTreeMap::new();
        let mut due = 0;
        for (i, result) in rx {
            waiting.insert(i, result);
            while let Some(result) = waiting.remove(&due) {
                let flow = result.and_then(|r| take(due, r));
                due += 1;
                match flow {
                    Ok(Flow::Continue) => {}
                    Ok(Flow::Stop) => stop.store(true, Ordering::SeqCst),
                    Err(e) => {
                        stop.store(true, Ordering::SeqCst);
                        return Err(e);
                    }
                }
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    /// A job that takes longer the lower its index, so that results arrive out of order.
    fn slow(i: usize) -> usize {
        std::thread::sleep(Duration::from_micros(((40 - i % 40) * 50) as u64));
        i * i
    }

    #[test]
    fn results_come_in_job_order_on_any_number_of_workers() {
        for workers in [1, 3, 8] {
            let mut seen = Vec::new();
            let inits = AtomicUsize::new(0);
            run_ordered(
                100,
                workers,
                || {
                    inits.fetch_add(1, Ordering::SeqCst);
                    Ok::<_, String>(())
                },
                |_, i| Ok(slow(i)),
                |i, r| {
                    assert_eq!(r, i * i);
                    seen.push(i);
                    Ok(Flow::Continue)
                },
            )
            .unwrap();
            assert_eq!(seen, (0..100).collect::<Vec<_>>(), "{workers} workers");
            assert!(inits.into_inner() <= workers);
        }
    }

    #[test]
    fn an_error_stops_the_jobs_after_the_results_before_it() {
        let ran = AtomicUsize::new(0);
        let mut seen = Vec::new();
        let r = run_ordered(
            10_000,
            4,
            || Ok(()),
            |_, i| {
                ran.fetch_add(1, Ordering::SeqCst);
                if i == 7 {
                    Err(format!("job {i}"))
                } else {
                    Ok(slow(i))
                }
            },
            |i, _| {
                seen.push(i);
                Ok(Flow::Continue)
            },
        );
        assert_eq!(r, Err("job 7".to_string()));
        assert_eq!(seen, (0..7).collect::<Vec<_>>());
        assert!(ran.into_inner() < 1000, "the handing out stopped");
    }

    #[test]
    fn an_error_of_the_taker_or_of_init_stops_it_too() {
        let mut seen = Vec::new();
        let r = run_ordered(
            10_000,
            4,
            || Ok(()),
            |_, i| Ok(slow(i)),
            |i, _| {
                seen.push(i);
                if i == 3 {
                    Err("taker")
                } else {
                    Ok(Flow::Continue)
                }
            },
        );
        assert_eq!((r, seen.len()), (Err("taker"), 4));
        let r = run_ordered(
            5,
            2,
            || Err::<(), _>("init"),
            |_, i| Ok(i),
            |_, _| unreachable!("no job runs without its state"),
        );
        assert_eq!(r, Err("init"));
    }

    #[test]
    fn a_stop_still_takes_every_job_begun() {
        let ran = AtomicUsize::new(0);
        let mut seen = Vec::new();
        run_ordered(
            10_000,
            4,
            || Ok::<_, ()>(()),
            |_, i| {
                ran.fetch_add(1, Ordering::SeqCst);
                Ok(slow(i))
            },
            |i, _| {
                seen.push(i);
                Ok(if i >= 5 { Flow::Stop } else { Flow::Continue })
            },
        )
        .unwrap();
        let ran = ran.into_inner();
        assert_eq!(seen, (0..ran).collect::<Vec<_>>());
        assert!((6..1000).contains(&ran), "{ran}");
        assert_eq!(
            run_ordered(
                0,
                4,
                || Err::<(), _>("no job, no state"),
                |_, i| Ok(i),
                |_, _| Ok(Flow::Continue)
            ),
            Ok(())
        );
    }
}
