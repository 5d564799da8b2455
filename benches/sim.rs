//! `World::step` benchmarks: `paper-fig11` (3 robots, dynamic controller, odometry noise) and the
//! scaling maps of `vrcsim bench` (teams of three among 50 obstacles), reported per step and, through
//! criterion's throughput, per robot-step; and one plan of the leader's planner through a 50 x 50 m maze.

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use vrcsim::bench;
use vrcsim::sim::{Scenario, World};

/// Times 100 steps from a world already 5 s into its run (formed, moving).
fn bench_world(c: &mut Criterion, name: &str, scenario: Scenario) {
    let mut warm = World::new(scenario).expect("a valid scenario");
    for _ in 0..500 {
        warm.step();
    }
    let robots = warm.robots.len() as u64;
    let mut group = c.benchmark_group("world_step");
    group.throughput(Throughput::Elements(100 * robots));
    if robots >= 1000 {
        group.sample_size(10);
    }
    group.bench_function(name, |b| {
        b.iter_batched_ref(
            || warm.clone(),
            |w| {
                for _ in 0..100 {
                    w.step();
                }
                black_box(w.time)
            },
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

fn world_step(c: &mut Criterion) {
    bench_world(c, "paper-fig11", Scenario::load("paper-fig11").expect("built-in"));
    for n in [10, 100, 1000] {
        bench_world(c, &format!("swarm-{n}"), bench::swarm(n).expect("valid"));
    }
}

/// Times one plan through the 50 x 50 m maze of `vrcsim bench` (grid, search, shortcuts, corners).
fn plan_maze(c: &mut Criterion) {
    let maze = Scenario::load(bench::PLAN_MAZE).expect("generated");
    let (obstacles, req) = bench::plan_request(&maze).expect("a goal team");
    let mut group = c.benchmark_group("planner");
    group.sample_size(20);
    group.bench_function(bench::PLAN_MAZE, |b| {
        b.iter(|| black_box(vrcsim::sim::planner::plan(&obstacles, &req).expect("the maze is solvable")))
    });
    group.finish();
}

criterion_group!(benches, world_step, plan_maze);
criterion_main!(benches);
