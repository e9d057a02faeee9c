//! Real robots: [`robots`] (the robots file: names, hosts, ids, folders, ssh options) and
//! [`swarm`] (flashing a controller and the runtime, starting, stopping and querying a swarm
//! over the system's OpenSSH client).

pub mod robots;
pub mod swarm;
