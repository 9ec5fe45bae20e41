//! foamexport: periodic spherical-void-phase foam REVs from statistics.
