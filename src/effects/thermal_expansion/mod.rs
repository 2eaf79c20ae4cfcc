//! The `thermal_expansion` pass (contract pass 3): the thermal log strain `theta`.

pub mod gpu;
