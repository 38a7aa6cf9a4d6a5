#[path = "../support/stances.rs"]
mod stances;
fn main() {
    for s in &stances::shipped_and_limited() {
        eprintln!("== {}", s.name);
        let p = polygon::compute(s, &polygon::Settings::default()).unwrap().unwrap();
        eprintln!("solves {}", p.solves);
    }
}
