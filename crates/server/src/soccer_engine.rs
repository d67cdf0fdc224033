//! `soccer::Simulation` as the server's [`Engine`](crate::Engine).
