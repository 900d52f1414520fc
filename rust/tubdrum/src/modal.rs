//! Modal analysis: gyroscopic modes, Campbell diagram, critical speeds, connectivity.
