//! The floor for the bus: a raw iceoryx2 event ping-pong between two processes, the same kind of
//! wake-up the lock-step uses each tick, with no payload and no work.
//!   pingpong pong RUN_ID &   pingpong ping RUN_ID [ROUND_TRIPS]
//! `ping` prints `pingpong_round_trip_us <mean>`.

use iceoryx2::prelude::*;
use simbus_shared::bus;
use std::time::{Duration, Instant};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (role, run_id) = (args.get(1).expect("ping|pong").clone(), args.get(2).expect("run id").clone());
    let n: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(20_000);
    let cfg = bus::run_config(&run_id).expect("run id");
    let node = NodeBuilder::new().config(&cfg).signal_handling_mode(SignalHandlingMode::Disabled).create::<bus::Svc>().expect("node");
    let event = |name: &str| node.service_builder(&name.try_into().unwrap()).event().open_or_create().expect("event service");
    let (ping, pong) = (event("bench/ping"), event("bench/pong"));
    let (tx, rx) = if role == "ping" {
        (ping.notifier_builder().create().unwrap(), pong.listener_builder().create().unwrap())
    } else {
        (pong.notifier_builder().create().unwrap(), ping.listener_builder().create().unwrap())
    };
    if role == "ping" {
        while ping.dynamic_config().number_of_listeners() < 1 {
            std::thread::sleep(Duration::from_millis(5));
        }
        let start = Instant::now();
        for _ in 0..n {
            tx.notify().unwrap();
            while rx.timed_wait(|_| {}, Duration::from_secs(1)).unwrap() == 0 {}
        }
        println!("pingpong_round_trip_us {:.2}", start.elapsed().as_secs_f64() * 1e6 / n as f64);
        tx.notify_with_custom_event_id(EventId::new(9)).unwrap();
    } else {
        let mut done = false;
        while !done {
            rx.timed_wait(|a| done |= a.id == EventId::new(9), Duration::from_secs(5)).unwrap();
            if !done {
                tx.notify().unwrap();
            }
        }
    }
}
