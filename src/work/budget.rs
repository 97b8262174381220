//! The memory budget of renders in flight: each reserves its estimated
//! bytes before it starts and gives them back when it ends, so concurrent
//! cost maps and exports cannot together outgrow the budget.
//!
//! Counted in KiB (a semaphore's permits are `u32` per reservation), rounded
//! up. A reservation larger than the whole budget is cut to the budget: it
//! runs, alone.

use std::sync::Arc;
use std::time::Duration;

use tokio::sync::{OwnedSemaphorePermit, Semaphore};

use crate::formats::MemoryGate;
use crate::formats::options::Held;
use crate::work::Overloaded;

/// Bytes a cost-map pixel reserves: 3 of RGB, up to as many again for the
/// encoded PNG (at worst stored uncompressed), and the per-cell colours.
pub const COSTMAP_PIXEL_BYTES: u64 = 8;
/// Bytes a Nav2 image reserves per cell: the cell's layer and the PGM byte.
pub const MAP_CELL_BYTES: u64 = 2;

/// A byte budget shared by every request.
#[derive(Debug, Clone)]
pub struct Budget {
    permits: Arc<Semaphore>,
    kib: u32,
}

/// Bytes held from the budget until dropped.
#[derive(Debug)]
pub struct Reservation(#[allow(dead_code)] OwnedSemaphorePermit);

impl Budget {
    /// A budget of `bytes` (at least 1 KiB, at most 4 TiB).
    pub fn new(bytes: u64) -> Budget {
        let kib = bytes.div_ceil(1024).clamp(1, u32::MAX as u64) as u32;
        Budget {
            permits: Arc::new(Semaphore::new(kib as usize)),
            kib,
        }
    }

    /// The whole budget, bytes.
    pub fn bytes(&self) -> u64 {
        self.kib as u64 * 1024
    }

    /// Bytes not reserved now.
    pub fn available(&self) -> u64 {
        self.permits.available_permits() as u64 * 1024
    }

    /// Reserves `bytes` if there is room now (work already on a worker must
    /// not wait on one); `None` when there is not.
    pub fn try_reserve(&self, bytes: u64) -> Option<Reservation> {
        let kib = bytes.div_ceil(1024).clamp(1, self.kib as u64) as u32;
        self.permits
            .clone()
            .try_acquire_many_owned(kib)
            .ok()
            .map(Reservation)
    }

    /// A [`MemoryGate`] on this budget, for the decodes of imports.
    pub fn gate(&self) -> MemoryGate {
        let budget = self.clone();
        MemoryGate::new(move |bytes| budget.try_reserve(bytes).map(|r| Box::new(r) as Held))
    }

    /// Reserves `bytes`, waiting up to `wait` for room; past it,
    /// [`Overloaded::Memory`].
    pub async fn reserve(&self, bytes: u64, wait: Duration) -> Result<Reservation, Overloaded> {
        let kib = bytes.div_ceil(1024).clamp(1, self.kib as u64) as u32;
        match tokio::time::timeout(wait, self.permits.clone().acquire_many_owned(kib)).await {
            Ok(Ok(permit)) => Ok(Reservation(permit)),
            // The semaphore is never closed; a timeout is the one way here.
            _ => Err(Overloaded::Memory { bytes }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn reservations_wait_for_room_and_give_it_back() {
        let budget = Budget::new(10 * 1024);
        let short = Duration::from_millis(0);
        let a = budget.reserve(6 * 1024, short).await.unwrap();
        assert_eq!(budget.available(), 4 * 1024);
        // 6 KiB more do not fit beside the first 6.
        assert_eq!(
            budget.reserve(6 * 1024, short).await.err(),
            Some(Overloaded::Memory { bytes: 6 * 1024 })
        );
        // At the limit: exactly the 4 KiB left fit; one byte past it waits.
        let b = budget.reserve(4 * 1024, short).await.unwrap();
        assert_eq!(budget.available(), 0);
        assert!(budget.reserve(1, short).await.is_err());
        drop(b);
        // A waiter gets the room once it is given back.
        let waiter = budget.reserve(4 * 1024, Duration::from_secs(60));
        let (held, ()) = tokio::join!(waiter, async { drop(a) });
        assert!(held.is_ok());
        drop(held);
        // Larger than the budget: cut to it, so it runs alone.
        let whole = budget.reserve(1 << 40, short).await.unwrap();
        assert_eq!(budget.available(), 0);
        drop(whole);
        assert_eq!(budget.available(), budget.bytes());
        // Without waiting: room now, or none.
        let held = budget.gate().hold(8 * 1024).unwrap();
        assert!(budget.try_reserve(4 * 1024).is_none());
        assert!(budget.gate().hold(4 * 1024).is_err());
        drop(held);
        assert!(budget.try_reserve(4 * 1024).is_some());
    }
}
