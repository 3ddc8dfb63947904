use dcarc_sim::Scenario;

const BASE: &str = include_str!("../../../examples/first_order_dcarc.toml");

#[test]
fn probe() {
    let cases: &[(&str, &str)] = &[
        (
            "{ kind = \"constant\" },",
            "{ kind = \"constant\", foo = 1 },",
        ),
        (
            "{ kind = \"sin\", omega = 2.0 },",
            "{ kind = \"sin\", omega = 2.0, foo = 1 },",
        ),
        (
            "{ kind = \"sin\", omega = 2.0 },",
            "{ kind = \"sine\", omega = 2.0 },",
        ),
        (
            "{ kind = \"sin\", omega = 2.0 },",
            "{ kind = \"sin\", omega = \"x\" },",
        ),
        ("{ kind = \"sin\", omega = 2.0 },", "{ kind = \"sin\" },"),
        (
            "disturbance = { kind = \"sinusoid\", amplitude = 0.2, frequency_hz = 2.0 }",
            "disturbance = { kind = \"zero\", amplitude = 0.2 }",
        ),
        (
            "disturbance = { kind = \"sinusoid\", amplitude = 0.2, frequency_hz = 2.0 }",
            "disturbance = { kind = \"sinusoid\", amplitude = 0.2, frequency_hz = 2.0, foo = 3 }",
        ),
        (
            "theta = [0.5, 1.0, -0.8, -0.3]",
            "theta = [0.5, \"a\", -0.8, -0.3]",
        ),
        ("k = 10.0", "k = \"ten\""),
        ("k = 10.0", ""),
        ("k = 10.0", "k = 10.0\nfoo = 1"),
        ("kind = \"sinusoids\"", "kind = \"sinusoids\"\nfoo = 1"),
        (
            "{ amplitude = 1.0, frequency_hz = 0.25 },",
            "{ amplitude = 1.0, frequency_hz = 0.25, foo = 1 },",
        ),
        ("order = 1", "order = 1.5"),
        ("order = 1", "order = -1"),
        ("x0 = [0.3]", "x0 = [0.3]\nx0 = [1.0]"),
        (
            "name = \"first_order_dcarc\"",
            "name = \"first_order_dcarc\"\nfoo = 1",
        ),
        ("t_end = 20.0", "t_end = 20.0\nfoo = 1"),
        ("law = \"dcarc\"", "law = \"pid\""),
        ("t_end = 20.0", "t_end = 20.0\n[sensor]\nfoo = 1"),
        ("t_end = 20.0", "t_end = 20.0\n[sensor]\nseed = -1"),
        ("t_end = 20.0", "t_end = 20.0\n[controller.u_limits]\na = 1"),
        ("delta_phi = \"computed\"", "u_limits = [1.0]"),
    ];
    for (from, to) in cases {
        let doc = BASE.replacen(from, to, 1);
        assert_ne!(doc, BASE);
        match Scenario::from_toml_str(&doc) {
            Ok(_) => println!("{to:?} => OK"),
            Err(e) => println!("{to:?} => {e:?}\n   display: {e}"),
        }
    }
}
