//! The hash-consing table of a [`super::Graph`]: which node, if any, is
//! already stored for a given content.
//!
//! The table maps a node's 64-bit hash to the newest node with that hash;
//! older nodes with the same hash are chained through `next` (one entry per
//! node, parallel to the arena). A node is stored once, in the arena: the
//! table holds ids only, so a lookup can be made from borrowed parts (a
//! sum's constant and term slice still in a scratch buffer) and nothing is
//! allocated unless the node is new. The hash is computed from the parts by
//! [`hash_pairs`] and [`hash_node`], the same function either way, and
//! mixed to all 64 bits (the table uses them as they are).
//!
//! Nothing here is ever iterated: ids come from the arena's order alone.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use super::{Id, Node, Num};

/// End of a chain in [`Interner::next`].
const NONE: u32 = u32::MAX;

/// A hasher for keys that are hashes already (the 64-bit mix of
/// [`hash_pairs`]): it passes a `u64` through.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Prehashed(u64);

impl Hasher for Prehashed {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        // not used by u64 keys; a fold for completeness
        for &b in bytes {
            self.0 = mix(self.0, u64::from(b));
        }
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = v;
    }
}

/// One step of the hash: rotate, xor a word, multiply (odd constant).
#[inline]
fn mix(h: u64, w: u64) -> u64 {
    (h.rotate_left(5) ^ w).wrapping_mul(0x9e37_79b9_7f4a_7c15)
}

/// The final avalanche (MurmurHash3's `fmix64`): every input bit reaches
/// every output bit, so the table may use any of them.
#[inline]
fn finish(mut h: u64) -> u64 {
    h ^= h >> 33;
    h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
    h ^= h >> 33;
    h = h.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
    h ^ (h >> 33)
}

/// Tags of the node kinds in the hash.
const TAG_NUM: u64 = 1;
const TAG_SYM: u64 = 2;
const TAG_ADD: u64 = 3;
const TAG_MUL: u64 = 4;
const TAG_CALL: u64 = 5;

/// The hash of a sum (`tag` [`TAG_ADD`], `k` its constant's bits) or a
/// product (`tag` [`TAG_MUL`], `k` 0) from its parts.
#[inline]
pub(crate) fn hash_pairs(tag: u64, k: u64, pairs: &[(Id, Num)]) -> u64 {
    let mut h = mix(mix(tag, k), pairs.len() as u64);
    for &(id, n) in pairs {
        h = mix(mix(h, u64::from(id.0)), n.0);
    }
    finish(h)
}

/// The hash of a sum's parts.
#[inline]
pub(crate) fn hash_add(konst: Num, terms: &[(Id, Num)]) -> u64 {
    hash_pairs(TAG_ADD, konst.0, terms)
}

/// The hash of a product's parts.
#[inline]
pub(crate) fn hash_mul(factors: &[(Id, Num)]) -> u64 {
    hash_pairs(TAG_MUL, 0, factors)
}

/// The hash of any node (equal to [`hash_add`] and [`hash_mul`] of its
/// parts for sums and products).
pub(crate) fn hash_node(n: &Node) -> u64 {
    match n {
        Node::Num(x) => finish(mix(TAG_NUM, x.0)),
        Node::Sym(s) => finish(mix(TAG_SYM, u64::from(s.0))),
        Node::Add(k, t) => hash_add(*k, t),
        Node::Mul(t) => hash_mul(t),
        Node::Call(f, a) => finish(mix(mix(TAG_CALL, *f as u64), u64::from(a.0))),
    }
}

/// The table: hash → newest node with it, and the chains of older ones.
#[derive(Clone, Debug, Default)]
pub(crate) struct Interner {
    heads: HashMap<u64, u32, BuildHasherDefault<Prehashed>>,
    /// For each node, the previous node with the same hash (or [`NONE`]).
    next: Vec<u32>,
    /// Nodes compared with a candidate: the table's work, deterministic.
    pub(crate) compared: u64,
}

impl Interner {
    /// The node among `nodes` with hash `h` for which `same` holds.
    #[inline]
    pub(crate) fn find(
        &mut self,
        nodes: &[Node],
        h: u64,
        same: impl Fn(&Node) -> bool,
    ) -> Option<Id> {
        let mut cur = *self.heads.get(&h)?;
        while cur != NONE {
            self.compared += 1;
            if same(&nodes[cur as usize]) {
                return Some(Id(cur));
            }
            cur = self.next[cur as usize];
        }
        None
    }

    /// Records that node `id` (just pushed to the arena, so `id` is its
    /// length minus one) has hash `h`.
    #[inline]
    pub(crate) fn insert(&mut self, h: u64, id: Id) {
        debug_assert_eq!(id.index(), self.next.len());
        let prev = self.heads.insert(h, id.0).unwrap_or(NONE);
        self.next.push(prev);
    }
}
