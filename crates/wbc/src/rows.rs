//! The QP's constraints as constraints add them: equality rows A_eq y = b_eq, inequality rows
//! A_in y ≥ b_in and bounds on single variables, each tagged with the constraint it came from so
//! that a failing row is reported by name.

use crate::WbcError;

/// Most rows a constraint adds in one period (its declared budget: the QP is sized from the sum,
/// so no row is ever dropped).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Budget {
    /// Equality rows.
    pub equalities: usize,
    /// Inequality rows.
    pub inequalities: usize,
}

/// Who added a row: a constraint's slot (or the formulation itself) and the constraint's own tag.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct RowTag {
    pub(crate) owner: Owner,
    pub(crate) tag: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Owner {
    /// The formulation's own bounds (λ ≥ 0 for point `tag`'s generators, s ≥ 0, free q̈).
    Generator,
    Slack,
    Free,
    Constraint(usize),
}

/// Two rows to fill: (a₁, b₁, a₂, b₂).
pub type RowPair<'r> = (&'r mut [f64], &'r mut f64, &'r mut [f64], &'r mut f64);

/// Row writer handed to a constraint.
#[derive(Debug)]
pub struct Rows<'a> {
    pub(crate) n: usize,
    pub(crate) a_eq: &'a mut [f64],
    pub(crate) b_eq: &'a mut [f64],
    pub(crate) me: usize,
    pub(crate) eq_tags: &'a mut Vec<RowTag>,
    pub(crate) a_in: &'a mut [f64],
    pub(crate) b_in: &'a mut [f64],
    pub(crate) mi: usize,
    pub(crate) in_tags: &'a mut Vec<RowTag>,
    pub(crate) lower: &'a mut [f64],
    pub(crate) upper: &'a mut [f64],
    pub(crate) lower_tags: &'a mut [RowTag],
    pub(crate) upper_tags: &'a mut [RowTag],
    pub(crate) owner: usize,
    pub(crate) eq_left: usize,
    pub(crate) in_left: usize,
}

impl Rows<'_> {
    /// Number of variables.
    #[must_use]
    pub fn n(&self) -> usize {
        self.n
    }

    fn over(kind: &'static str) -> WbcError {
        // The formulation puts the constraint's name in.
        WbcError::RowBudget {
            constraint: String::new(),
            kind,
        }
    }

    /// A new equality row a y = b, zeroed: returns (a, b) to fill.
    ///
    /// # Errors
    /// [`WbcError::RowBudget`] past the constraint's declared budget.
    pub fn equality(&mut self, tag: usize) -> Result<(&mut [f64], &mut f64), WbcError> {
        if self.eq_left == 0 {
            return Err(Self::over("equality"));
        }
        self.eq_left -= 1;
        let (n, m) = (self.n, self.me);
        self.me += 1;
        self.eq_tags.push(RowTag {
            owner: Owner::Constraint(self.owner),
            tag,
        });
        let a = &mut self.a_eq[m * n..(m + 1) * n];
        a.fill(0.0);
        self.b_eq[m] = 0.0;
        Ok((a, &mut self.b_eq[m]))
    }

    /// A new inequality row a y ≥ b, zeroed: returns (a, b) to fill.
    ///
    /// # Errors
    /// [`WbcError::RowBudget`] past the constraint's declared budget.
    pub fn inequality(&mut self, tag: usize) -> Result<(&mut [f64], &mut f64), WbcError> {
        if self.in_left == 0 {
            return Err(Self::over("inequality"));
        }
        self.in_left -= 1;
        let (n, m) = (self.n, self.mi);
        self.mi += 1;
        self.in_tags.push(RowTag {
            owner: Owner::Constraint(self.owner),
            tag,
        });
        let a = &mut self.a_in[m * n..(m + 1) * n];
        a.fill(0.0);
        self.b_in[m] = 0.0;
        Ok((a, &mut self.b_in[m]))
    }

    /// Two new inequality rows a₁ y ≥ b₁ and a₂ y ≥ b₂, zeroed, for a constraint that writes a
    /// quantity's two sides at once (a₂ is often −a₁): returns (a₁, b₁, a₂, b₂) to fill.
    ///
    /// # Errors
    /// [`WbcError::RowBudget`] unless two rows are left in the constraint's declared budget.
    pub fn inequality_pair(&mut self, tags: [usize; 2]) -> Result<RowPair<'_>, WbcError> {
        if self.in_left < 2 {
            return Err(Self::over("inequality"));
        }
        self.in_left -= 2;
        let (n, m) = (self.n, self.mi);
        self.mi += 2;
        for tag in tags {
            self.in_tags.push(RowTag {
                owner: Owner::Constraint(self.owner),
                tag,
            });
        }
        let (a1, a2) = self.a_in[m * n..(m + 2) * n].split_at_mut(n);
        a1.fill(0.0);
        a2.fill(0.0);
        let (b1, b2) = self.b_in[m..m + 2].split_at_mut(1);
        b1[0] = 0.0;
        b2[0] = 0.0;
        Ok((a1, &mut b1[0], a2, &mut b2[0]))
    }

    /// The current bounds of variable `var`.
    #[must_use]
    pub fn bounds(&self, var: usize) -> (f64, f64) {
        (self.lower[var], self.upper[var])
    }

    /// Raises the lower bound of `var` to `value` if that is tighter.
    pub fn tighten_lower(&mut self, var: usize, value: f64, tag: usize) {
        if value > self.lower[var] {
            self.lower[var] = value;
            self.lower_tags[var] = RowTag {
                owner: Owner::Constraint(self.owner),
                tag,
            };
        }
    }

    /// Lowers the upper bound of `var` to `value` if that is tighter.
    pub fn tighten_upper(&mut self, var: usize, value: f64, tag: usize) {
        if value < self.upper[var] {
            self.upper[var] = value;
            self.upper_tags[var] = RowTag {
                owner: Owner::Constraint(self.owner),
                tag,
            };
        }
    }

    /// Sets the lower bound of `var` (keeping who set it), for a constraint that relaxes a bound
    /// it set itself.
    pub fn set_lower(&mut self, var: usize, value: f64) {
        self.lower[var] = value;
    }

    /// Sets the upper bound of `var` (keeping who set it), for a constraint that must resolve a
    /// crossing of its own bounds.
    pub fn set_upper(&mut self, var: usize, value: f64) {
        self.upper[var] = value;
    }
}
