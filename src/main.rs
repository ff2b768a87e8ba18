fn main() {
    println!("lucent");
}
