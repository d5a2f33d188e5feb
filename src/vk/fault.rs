//! Fault injection for tests: a [`FaultPlan`] such as `alloc:2,submit:1` makes the N-th call of that
//! kind on a device opened with it fail as the driver would. Kinds: `alloc` (gpu-allocator out of
//! device memory), `submit` (vkQueueSubmit: VK_ERROR_DEVICE_LOST), `fence` (vkWaitForFences:
//! timeout), `lost` (vkWaitForFences: VK_ERROR_DEVICE_LOST). Clones share their counts, so one plan
//! given to several devices counts calls across all of them. Empty (and free) by default.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{Error, Result};

/// A point where a fault can be injected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Fault {
    /// A buffer allocation.
    Alloc,
    /// A queue submission.
    Submit,
    /// A fence wait that times out.
    Fence,
    /// A fence wait that reports the device lost.
    Lost,
}

const KINDS: [(&str, Fault); 4] = [
    ("alloc", Fault::Alloc),
    ("submit", Fault::Submit),
    ("fence", Fault::Fence),
    ("lost", Fault::Lost),
];

/// Which calls fail, and the calls counted so far.
#[derive(Clone, Debug, Default)]
pub struct FaultPlan {
    plan: Vec<(Fault, u64)>,
    counts: Arc<[AtomicU64; 4]>,
}

impl std::str::FromStr for FaultPlan {
    type Err = Error;
    /// Parses `KIND:N[,KIND:N…]` (N ≥ 1); empty is no fault.
    ///
    /// ```
    /// let p: vkbrdf::vk::FaultPlan = "alloc:2, submit:1".parse().unwrap();
    /// assert!(!p.is_empty());
    /// assert!("alloc:0".parse::<vkbrdf::vk::FaultPlan>().is_err());
    /// assert!("oom:1".parse::<vkbrdf::vk::FaultPlan>().is_err());
    /// ```
    fn from_str(s: &str) -> Result<FaultPlan> {
        let mut plan = Vec::new();
        for item in s.split(',').map(str::trim).filter(|i| !i.is_empty()) {
            let bad = || {
                Error::invalid(format!(
                    "fault `{item}` is not KIND:N with KIND alloc, submit, fence or lost and N >= 1"
                ))
            };
            let (k, n) = item.split_once(':').ok_or_else(bad)?;
            let kind = KINDS
                .iter()
                .find(|(name, _)| *name == k.trim())
                .ok_or_else(bad)?
                .1;
            let n: u64 = n.trim().parse().ok().filter(|&n| n >= 1).ok_or_else(bad)?;
            plan.push((kind, n));
        }
        Ok(FaultPlan {
            plan,
            counts: Arc::default(),
        })
    }
}

impl FaultPlan {
    /// Whether no fault is planned.
    pub fn is_empty(&self) -> bool {
        self.plan.is_empty()
    }

    /// Counts a call of `kind` and says whether this one must fail.
    pub(crate) fn hit(&self, kind: Fault) -> bool {
        if self.plan.is_empty() {
            return false;
        }
        let i = KINDS.iter().position(|(_, k)| *k == kind).unwrap_or(0);
        let n = self.counts[i].fetch_add(1, Ordering::SeqCst) + 1;
        self.plan.iter().any(|&(k, at)| k == kind && at == n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_nth_call_fails_and_clones_share_the_count() {
        let p: FaultPlan = "submit:2".parse().unwrap();
        let q = p.clone();
        assert!(!p.hit(Fault::Submit));
        assert!(q.hit(Fault::Submit));
        assert!(!p.hit(Fault::Submit));
        assert!(!p.hit(Fault::Alloc));
        assert!(!FaultPlan::default().hit(Fault::Alloc));
    }
}
