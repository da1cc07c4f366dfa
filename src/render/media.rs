//! The stack of transparent objects a ray is inside, for choosing the indices of refraction.
//!
//! Ray Tracing Gems ch. 11 ("Automatic Handling of Materials in Nested Volumes") keeps such a
//! stack per ray. The medium a ray travels in is the most recently entered object still on the
//! stack (air, index 1, when it is empty). The bound is [`MAX_MEDIA`] objects.

/// The most nested transparent objects a ray tracks: 8, picked by gut feeling — a bubble in
/// glass in water uses 3. Entering a ninth forgets the outermost, so the innermost eight (the
/// ones whose boundaries the ray can meet next) stay right.
pub const MAX_MEDIA: usize = 8;

/// A bounded stack of object ids, outermost first.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MediaStack {
    len: u8,
    ids: [u32; MAX_MEDIA],
}

impl MediaStack {
    /// The empty stack: the ray is in air.
    pub const EMPTY: MediaStack = MediaStack {
        len: 0,
        ids: [0; MAX_MEDIA],
    };

    /// The objects on the stack, outermost first.
    pub fn as_slice(&self) -> &[u32] {
        &self.ids[..self.len as usize]
    }

    /// The medium the ray travels in, `None` for air.
    pub fn top(&self) -> Option<u32> {
        self.as_slice().last().copied()
    }

    /// Enters `id`; when the stack is full the outermost entry is forgotten.
    pub fn push(&mut self, id: u32) {
        if self.len as usize == MAX_MEDIA {
            self.ids.copy_within(1.., 0);
            self.len -= 1;
        }
        self.ids[self.len as usize] = id;
        self.len += 1;
    }

    /// Leaves `id`: removes its innermost entry. Returns whether it was on the stack.
    pub fn remove(&mut self, id: u32) -> bool {
        let len = self.len as usize;
        match self.ids[..len].iter().rposition(|&x| x == id) {
            Some(i) => {
                self.ids.copy_within(i + 1..len, i);
                self.len -= 1;
                true
            }
            None => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn push_remove_and_overflow() {
        let mut s = MediaStack::EMPTY;
        assert_eq!(s.top(), None);
        s.push(3);
        s.push(5);
        assert_eq!(s.top(), Some(5));
        assert!(s.remove(3));
        assert_eq!(s.as_slice(), &[5]);
        assert!(!s.remove(3));
        for i in 0..10 {
            s.push(i);
        }
        assert_eq!(s.as_slice(), &[2, 3, 4, 5, 6, 7, 8, 9]);
    }
}
