//! The policies, one file each; [`crate::registry`] names them.

pub mod budge2009;
pub mod dmda;
pub mod gmb;
pub mod gmb_predict;
pub mod greedy_locality;
pub mod work_queue;
