fn main() {
    let mut args = std::env::args().skip(1);
    let method: fsm_format::Method = args.next().unwrap().parse().unwrap();
    let s = args.next().unwrap();
    let c = fsm_format::automode::parse(method, &s, Default::default()).unwrap();
    println!("{:?}", c.warnings);
    println!("{}", fsm_format::text::write(&c.controller));
    println!("{}", fsm_format::describe::describe(&c.controller));
    println!("{}", fsm_format::describe::dot(&c.controller).unwrap());
}
