pub mod msgs;
