use hal::rng::{Draw, generator};
use std::hint::black_box;
use std::time::Instant;
fn main() {
    let mut g = generator(1);
    let n = 100_000_000u64;
    let t = Instant::now();
    let mut acc = 0.0;
    for _ in 0..n {
        acc += g.uniform();
    }
    black_box(acc);
    println!("uniform: {:.2} ns", t.elapsed().as_nanos() as f64 / n as f64);
    let t = Instant::now();
    let mut c = 0u64;
    for _ in 0..n {
        c += u64::from(g.bernoulli(0.8));
    }
    black_box(c);
    println!("bernoulli: {:.2} ns", t.elapsed().as_nanos() as f64 / n as f64);
    let t = Instant::now();
    for _ in 0..n / 10 {
        acc += g.standard_normal_pair().0;
    }
    black_box(acc);
    println!("normal pair: {:.2} ns", t.elapsed().as_nanos() as f64 / (n / 10) as f64);
    let t = Instant::now();
    for i in 0..n / 10 {
        acc += (i as f64 * 0.001).atan2(0.3 + i as f64 * 1e-9);
    }
    black_box(acc);
    println!("atan2: {:.2} ns", t.elapsed().as_nanos() as f64 / (n / 10) as f64);
}
