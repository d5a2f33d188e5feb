//! Fault injection for tests: `VKBRDF_FAULT=KIND:N[,KIND:N…]` makes the N-th call of that kind in
//! this process fail as the driver would. Kinds: `alloc` (gpu-allocator out of device memory),
//! `submit` (vkQueueSubmit: VK_ERROR_DEVICE_LOST), `fence` (vkWaitForFences: timeout), `lost`
//! (vkWaitForFences: VK_ERROR_DEVICE_LOST). Never set in normal runs.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

/// A point where a fault can be injected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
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

fn plan() -> &'static Vec<(Fault, u64)> {
    static PLAN: OnceLock<Vec<(Fault, u64)>> = OnceLock::new();
    PLAN.get_or_init(|| {
        std::env::var("VKBRDF_FAULT")
            .unwrap_or_default()
            .split(',')
            .filter_map(|item| {
                let (k, n) = item.split_once(':')?;
                let kind = KINDS.iter().find(|(name, _)| *name == k.trim())?.1;
                Some((kind, n.trim().parse().ok()?))
            })
            .collect()
    })
}

static COUNTS: [AtomicU64; 4] = [
    AtomicU64::new(0),
    AtomicU64::new(0),
    AtomicU64::new(0),
    AtomicU64::new(0),
];

/// Counts a call of `kind` and says whether this one must fail.
pub fn hit(kind: Fault) -> bool {
    let plan = plan();
    if plan.is_empty() {
        return false;
    }
    let i = KINDS.iter().position(|(_, k)| *k == kind).unwrap_or(0);
    let n = COUNTS[i].fetch_add(1, Ordering::SeqCst) + 1;
    plan.iter().any(|&(k, at)| k == kind && at == n)
}
