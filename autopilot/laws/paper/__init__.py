"""The paper's laws (Fig. 1): inner loop Eq. 21, outer loop Eq. 29, rudder laws A4 and beta hold, the 5-DOF
composition and the 6-DOF host form."""
