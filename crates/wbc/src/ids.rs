//! Typed handles of the objects a [`Controller`](crate::Controller) holds. A handle is the slot
//! the object was put in; slots are never reused, so a handle stays valid (or names a removed
//! object, an error) whatever else is added or removed.

macro_rules! id {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(pub(crate) usize);

        impl $name {
            /// The slot number (order of addition, from 0).
            #[must_use]
            pub fn index(self) -> usize {
                self.0
            }
        }
    };
}

id!(
    /// A task of the controller's cost.
    TaskId
);
id!(
    /// A constraint of the controller's QP.
    ConstraintId
);
id!(
    /// A contact of the controller (its slot in [`Command::contact_forces`](crate::Command)).
    ContactId
);

/// Objects in never-reused slots.
#[derive(Debug, Clone)]
pub(crate) struct Slots<T> {
    items: Vec<Option<T>>,
}

impl<T> Default for Slots<T> {
    fn default() -> Self {
        Self { items: Vec::new() }
    }
}

impl<T> Slots<T> {
    pub(crate) fn push(&mut self, item: T) -> usize {
        self.items.push(Some(item));
        self.items.len() - 1
    }

    pub(crate) fn get(&self, i: usize) -> Option<&T> {
        self.items.get(i).and_then(Option::as_ref)
    }

    pub(crate) fn get_mut(&mut self, i: usize) -> Option<&mut T> {
        self.items.get_mut(i).and_then(Option::as_mut)
    }

    pub(crate) fn remove(&mut self, i: usize) -> Option<T> {
        self.items.get_mut(i).and_then(Option::take)
    }

    /// Number of slots, removed ones included.
    pub(crate) fn slots(&self) -> usize {
        self.items.len()
    }

    pub(crate) fn iter(&self) -> impl Iterator<Item = (usize, &T)> {
        self.items
            .iter()
            .enumerate()
            .filter_map(|(i, t)| t.as_ref().map(|t| (i, t)))
    }

    pub(crate) fn iter_mut(&mut self) -> impl Iterator<Item = (usize, &mut T)> {
        self.items
            .iter_mut()
            .enumerate()
            .filter_map(|(i, t)| t.as_mut().map(|t| (i, t)))
    }
}
