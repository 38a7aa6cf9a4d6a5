#[path = "../support/stances.rs"]
mod stances;
fn main() {
    let s = &stances::shipped_and_limited()[0];
    for _ in 0..300 {
        let _ = polygon::compute(s, &polygon::Settings::default()).unwrap().unwrap();
    }
}
