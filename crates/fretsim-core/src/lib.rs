//! # fretsim-core
//!
//! Physics core of fretsim: the vibration of a straight heat-exchanger tube
//! against loose supports in cross flow, and the fretting wear it causes.
//! The model is the one of Hassan, Weaver & Dokainish (2005), "A new
//! tube/support impact model for heat exchanger tubes" (HWD05 below), with the
//! errata of the project's physics notes applied.
//!
//! Units are SI throughout (m, kg, s, N, Pa, W). This crate does no I/O: the
//! case file, CSV tables and result files live in `fretsim-io`.
//!
//! Layers, from the bottom:
//! - [`tube`]: the tube description (nodes, section, material, boundary
//!   conditions) and its degree-of-freedom layout;
//! - [`beam`]: 3D Euler-Bernoulli beam elements, assembly, line loads;
//! - [`modal`]: the unconstrained modes (supports inactive), mass normalised
//!   and checked;
//! - [`excitation`]: turbulence spectra, random-phase synthesis, Welch PSD;
//! - [`contact`]: tube/support contact laws (single point, edge, segment);
//! - [`friction`]: velocity-limited, spring-damper and force-balance friction;
//! - [`integrator`]: modal Newmark average-acceleration step with the
//!   pseudo-force iteration of HWD05 Sect. 2.3;
//! - [`stats`]: the statistics of the field (r.m.s. impact force, contact
//!   ratio, work rate, contact pressure) accumulated while stepping;
//! - [`timestep`]: the time step, by HWD05's rule or from the contact,
//!   response and forcing time scales;
//! - [`simulation`]: the driver that ties a [`case::Case`] to a result;
//! - [`wear`]: the work-rate wear law, scar geometries and the growth of the
//!   clearance with wear (HWD05 Sect. 4).
#![deny(missing_docs)]

pub mod beam;
pub mod canonical;
pub mod case;
pub mod contact;
pub mod excitation;
pub mod forcing;
pub mod friction;
pub mod integrator;
pub mod memory;
pub mod modal;
pub mod shape;
pub mod simulation;
pub mod statics;
pub mod stats;
pub mod timestep;
pub mod tube;
pub mod wear;

/// Version of this crate, recorded in every output.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
