//! A fixed-capacity replay buffer with uniform sampling (with replacement),
//! as in DQN: once full, the oldest transition is overwritten.

use rand::Rng;

/// A ring buffer of transitions.
#[derive(Debug, Clone)]
pub struct Replay<T> {
    items: Vec<T>,
    capacity: usize,
    next: usize,
}

impl<T> Replay<T> {
    /// An empty buffer holding at most `capacity` (≥ 1) transitions.
    pub fn new(capacity: usize) -> Self {
        let capacity = capacity.max(1);
        Replay {
            items: Vec::with_capacity(capacity.min(1 << 16)),
            capacity,
            next: 0,
        }
    }

    pub fn len(&self) -> usize {
        self.items.len()
    }

    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Adds a transition, overwriting the oldest one when full; returns the
    /// slot it went to (the index [`get`](Self::get) reads it at), so side
    /// data of variable length can live in a parallel buffer.
    pub fn push(&mut self, item: T) -> usize {
        let slot = self.next;
        if self.items.len() < self.capacity {
            self.items.push(item);
        } else {
            self.items[slot] = item;
        }
        self.next = (self.next + 1) % self.capacity;
        slot
    }

    /// Fills `out` with `batch` indices drawn uniformly with replacement.
    /// The buffer must not be empty.
    pub fn sample_indices<R: Rng + ?Sized>(&self, batch: usize, rng: &mut R, out: &mut Vec<usize>) {
        assert!(
            !self.items.is_empty(),
            "sampling from an empty replay buffer"
        );
        out.clear();
        out.extend((0..batch).map(|_| rng.random_range(0..self.items.len())));
    }

    pub fn get(&self, i: usize) -> &T {
        &self.items[i]
    }
}

/// Per-jammer targets kept beside a [`Replay`]'s transitions, M per slot
/// (the slot [`Replay::push`] returned), so a learner that acts per jammer
/// never forms a joint index. Stored as u16: a game has at most 11 585 Blue
/// nodes (T·M·N² ≤ 2^27).
#[derive(Debug, Clone)]
pub struct SlotTargets {
    m: usize,
    data: Vec<u16>,
}

impl SlotTargets {
    /// An empty store for M jammers.
    pub fn new(m: usize) -> Self {
        SlotTargets {
            m,
            data: Vec::new(),
        }
    }

    /// Stores `targets` (M long) at `slot`.
    pub fn set(&mut self, slot: usize, targets: &[usize]) {
        let m = self.m;
        if self.data.len() < (slot + 1) * m {
            self.data.resize((slot + 1) * m, 0);
        }
        for (d, &t) in self.data[slot * m..(slot + 1) * m].iter_mut().zip(targets) {
            *d = t as u16;
        }
    }

    /// Copies the targets at `slot` into `out` (M long).
    pub fn read_into(&self, slot: usize, out: &mut [usize]) {
        let m = self.m;
        for (o, &t) in out.iter_mut().zip(&self.data[slot * m..(slot + 1) * m]) {
            *o = usize::from(t);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn overwrites_oldest_when_full() {
        let mut r = Replay::new(3);
        for i in 0..5 {
            r.push(i);
        }
        assert_eq!(r.len(), 3);
        let mut held: Vec<i32> = (0..3).map(|i| *r.get(i)).collect();
        held.sort();
        assert_eq!(held, vec![2, 3, 4]);
    }

    #[test]
    fn samples_every_slot() {
        let mut r = Replay::new(4);
        for i in 0..4 {
            r.push(i);
        }
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let mut idx = Vec::new();
        r.sample_indices(400, &mut rng, &mut idx);
        for slot in 0..4 {
            assert!(idx.contains(&slot));
        }
    }
}
