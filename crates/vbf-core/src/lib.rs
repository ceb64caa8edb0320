//! vbf-core: a first-principles model of vibratory bowl feeders, in pure Rust.
//!
//! One module per concept, each following a section of the paper
//! (`shared/reference/vibratory-bowl-feeders-paper.txt`, corrected where it errs:
//! see `docs/errata.md`):
//! - [`screw`]: twists, wrenches, adjoint transforms (§II)
//! - [`spring`]: leaves, stacks and their symmetric placement (§III, §IV)
//! - [`bowl`]: inertia and drive wrench (§V)
//! - [`response`]: modes and steady states (§V)
//! - [`track`]: the track ellipse and the hop check (§VI, §VII)
//! - [`resonance`]: the frequency of maximal track motion (§VI)
//! - [`design`], [`model`], [`analysis`]: a design file's keys, its linear model, and
//!   the report of `vbf analyze`.
//! - [`sweep`], [`sweep_full`]: design sweeps, the symmetric model's closed forms over
//!   large grids, and designs with unequal stacks or a base through the general model.
//! - [`vary`], [`sensitivity`], [`tune`]: a design with one key changed, the derivatives
//!   of the working mode and the stroke by Ridders' extrapolation, and the search for the
//!   value of one key that tunes the working mode to the drive.

pub mod analysis;
pub mod bowl;
pub mod circumference;
pub mod convey;
pub mod design;
pub mod document;
pub mod error;
pub mod feed;
pub mod layout;
pub mod model;
pub mod numeric;
pub mod plausibility;
pub mod resonance;
pub mod schema;
pub mod sensitivity;
pub mod response;
pub mod screw;
pub mod spring;
pub mod text;
pub mod sweep;
pub mod sweep_full;
pub mod tolerance;
pub mod track;
pub mod tune;
pub mod vary;

pub use analysis::{analyze, frequency_response, Analysis};
pub use design::{Design, DesignValues};
pub use error::{Result, VbfError};
