//! Cross-validation folds: leave-one-out, or K seeded folds.

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

/// How to split the patches for cross-validation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    /// Every patch its own fold (exact leave-one-out, the default).
    LeaveOneOut,
    /// K folds of (nearly) equal size, patches assigned by a seeded shuffle.
    KFold { k: usize, seed: u64 },
}

/// An assignment of every patch to one fold.
#[derive(Clone, Debug, PartialEq)]
pub struct Folds {
    /// `fold_of[i]`: the fold that holds out patch `i`.
    fold_of: Vec<usize>,
    count: usize,
}

impl Folds {
    /// Leave-one-out over `n` patches.
    pub fn leave_one_out(n: usize) -> Self {
        Self {
            fold_of: (0..n).collect(),
            count: n,
        }
    }

    /// `k` folds over `n` patches (2 <= k <= n), seeded.
    pub fn k_fold(n: usize, k: usize, seed: u64) -> Self {
        let mut order: Vec<usize> = (0..n).collect();
        order.shuffle(&mut Xoshiro256PlusPlus::seed_from_u64(seed));
        let mut fold_of = vec![0; n];
        for (rank, &i) in order.iter().enumerate() {
            fold_of[i] = rank % k;
        }
        Self { fold_of, count: k }
    }

    /// The folds a scheme gives over `n` patches.
    pub fn new(scheme: Scheme, n: usize) -> Self {
        match scheme {
            Scheme::LeaveOneOut => Self::leave_one_out(n),
            Scheme::KFold { k, seed } => Self::k_fold(n, k, seed),
        }
    }

    /// Number of folds.
    pub fn count(&self) -> usize {
        self.count
    }

    /// The fold that holds out patch `i`.
    pub fn fold_of(&self, i: usize) -> usize {
        self.fold_of[i]
    }

    /// Patches held out by fold `f`, ascending.
    pub fn held_out(&self, f: usize) -> Vec<usize> {
        (0..self.fold_of.len())
            .filter(|&i| self.fold_of[i] == f)
            .collect()
    }

    /// Patches fold `f` trains on, ascending.
    pub fn training(&self, f: usize) -> Vec<usize> {
        (0..self.fold_of.len())
            .filter(|&i| self.fold_of[i] != f)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn k_fold_partitions_evenly_and_is_seeded() {
        let f = Folds::k_fold(23, 5, 7);
        let sizes: Vec<usize> = (0..5).map(|k| f.held_out(k).len()).collect();
        assert_eq!(sizes.iter().sum::<usize>(), 23);
        assert!(sizes.iter().all(|&s| s == 4 || s == 5), "{sizes:?}");
        assert_eq!(f, Folds::k_fold(23, 5, 7));
        assert_ne!(f, Folds::k_fold(23, 5, 8));
        for k in 0..5 {
            assert_eq!(f.held_out(k).len() + f.training(k).len(), 23);
        }
    }
}
