//! Independent scenarios on the machine's cores: the evaluation's operating points are
//! separate simulations, so they run on worker threads and come back in their order.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Workers used by [`map`]: the available parallelism, at most 2 (the evaluation shares the
/// machine).
pub fn workers() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get().min(2))
}

/// `f` over `items` on [`workers`] threads; results in the order of `items`, the first error
/// (in that order) if any.
pub fn map<T: Sync, R: Send>(
    items: &[T],
    f: impl Fn(&T) -> Result<R, String> + Sync,
) -> Result<Vec<R>, String> {
    let next = AtomicUsize::new(0);
    let slots: Mutex<Vec<Option<Result<R, String>>>> =
        Mutex::new((0..items.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..workers() {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(item) = items.get(i) else { break };
                    let r = f(item);
                    if let Ok(mut v) = slots.lock() {
                        v[i] = Some(r);
                    }
                }
            });
        }
    });
    let v = slots
        .into_inner()
        .map_err(|_| "a worker panicked".to_string())?;
    v.into_iter()
        .map(|r| r.unwrap_or_else(|| Err("a worker panicked".into())))
        .collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn results_keep_their_order_and_errors_surface() {
        let items: Vec<u32> = (0..20).collect();
        let v = super::map(&items, |&x| Ok(x * 2)).unwrap();
        assert_eq!(v, (0..20).map(|x| x * 2).collect::<Vec<_>>());
        let e = super::map(&items, |&x| {
            if x == 7 {
                Err(format!("bad {x}"))
            } else {
                Ok(x)
            }
        });
        assert_eq!(e, Err("bad 7".into()));
    }
}
