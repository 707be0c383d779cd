//! The scheduling policies, one file each.

pub mod work_queue;
