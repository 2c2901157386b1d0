//! The 4-DOF ROV of Paper B (under construction).
