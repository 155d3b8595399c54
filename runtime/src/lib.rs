
pub mod events;
pub mod integrate;
