//! The planner's caches: small values per packed key (sweep results per shape
//! and move, heuristic values per angles).

use rustc_hash::FxHashMap;

/// Most entries of each cache (sweep results per shape and move, heuristic
/// values per angles), about 48 bytes each.
pub(super) const MAX_CACHED: usize = 1 << 20;

/// Small values per packed key: a flat table when every key is below 2^20
/// (allocated zeroed, so only the pages a search touches are ever written),
/// else a hash map of at most [`MAX_CACHED`] entries ([`Cache::new`]: later
/// values are not kept); or a hash map of every entry ([`Cache::keeping_all`]).
pub(super) enum Cache<T> {
    /// 0: not known yet; 1 + the value.
    Flat(Vec<T>),
    /// The entries, and the most kept.
    Map(FxHashMap<u128, T>, usize),
}

/// A value of a [`Cache`]: stored + 1 in its flat table.
pub(super) trait CacheValue: Copy + Default + PartialEq {
    fn up(self) -> Self;
    fn down(self) -> Self;
}

impl CacheValue for u8 {
    fn up(self) -> Self {
        self + 1
    }
    fn down(self) -> Self {
        self - 1
    }
}

impl CacheValue for u32 {
    fn up(self) -> Self {
        self + 1
    }
    fn down(self) -> Self {
        self - 1
    }
}

impl<T: CacheValue> Cache<T> {
    pub(super) const FLAT_BITS: u32 = 20;

    /// A cache for keys of `bits` bits.
    pub(super) fn new(bits: u32) -> Self {
        if bits <= Self::FLAT_BITS {
            Self::Flat(vec![T::default(); 1 << bits])
        } else {
            Self::Map(FxHashMap::default(), MAX_CACHED)
        }
    }

    /// A map that keeps every entry: for the few keys of one query (a few
    /// thousand angles of the base bound's atlas) a flat table's pages cost
    /// more than hashing — every page written the first time is a page fault
    /// (measured in docs/log/benchmarks-2026-12.md).
    pub(super) fn keeping_all() -> Self {
        Self::Map(FxHashMap::default(), usize::MAX)
    }

    pub(super) fn get(&self, key: u128) -> Option<T> {
        match self {
            Self::Flat(t) => Some(t[key as usize]).filter(|&v| v != T::default()).map(T::down),
            Self::Map(m, _) => m.get(&key).copied(),
        }
    }

    pub(super) fn insert(&mut self, key: u128, value: T) {
        match self {
            Self::Flat(t) => t[key as usize] = value.up(),
            Self::Map(m, most) if m.len() < *most => {
                m.insert(key, value);
            }
            Self::Map(..) => {}
        }
    }
}
