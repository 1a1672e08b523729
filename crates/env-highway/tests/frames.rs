//! highway-env's own pictures, drawn again: every scene of `data/golden/frames/<id>/`
//! (recorded by `tools/record_frames.py`) is drawn from its recorded vehicles and objects
//! on the id's road, as the `rgb_array` frame and as the newest frame of the
//! `GrayscaleObservation`, and compared with the reference's PNG pixel for pixel; the
//! stacking of the pictures, the TupleObservation, and the frames' files (PNG, GIF).
#![cfg(feature = "render")]

use std::path::{Path, PathBuf};

use env_highway::render::{self, Body, Frame, Look, View};
use env_highway::scenarios::any::AnyScenarioEnv;
use env_highway::{HighwayConfig, HighwayEnv};
use serde_json::{Value, json};

fn frames_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/golden/frames")
}

/// A PNG as RGB pixels.
fn read_png(path: &Path) -> Frame {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    assert_eq!(info.bit_depth, png::BitDepth::Eight, "{}", path.display());
    let pixels = buf[..info.buffer_size()]
        .chunks(channels)
        .flat_map(|p| match channels {
            1 | 2 => [p[0], p[0], p[0]],
            _ => [p[0], p[1], p[2]],
        })
        .collect();
    Frame {
        width: info.width,
        height: info.height,
        pixels,
    }
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

fn point(v: &Value) -> [f64; 2] {
    [f(&v[0]), f(&v[1])]
}

/// The recorded bodies: objects, then vehicles, in road order.
fn bodies(frame: &Value) -> Vec<Body> {
    let mut out = Vec::new();
    for o in frame["objects"].as_array().unwrap() {
        let kind = match o["kind"].as_str().unwrap() {
            "Obstacle" => env_highway::objects::ObjectKind::Obstacle,
            "Landmark" => env_highway::objects::ObjectKind::Landmark,
            other => panic!("no drawing for object class {other}"),
        };
        let colour = render::object_colour(
            kind,
            o["crashed"].as_bool().unwrap(),
            o["hit"].as_bool().unwrap(),
        );
        out.push(Body {
            position: point(&o["position"]),
            heading: f(&o["heading"]),
            look: Look::Object(colour),
        });
    }
    for v in frame["vehicles"].as_array().unwrap() {
        let kind = match v["kind"].as_str().unwrap() {
            "MDPVehicle" => env_highway::vehicle::VehicleKind::Mdp,
            "IDMVehicle" => env_highway::vehicle::VehicleKind::Idm,
            other => panic!("no drawing for vehicle class {other}"),
        };
        out.push(Body {
            position: point(&v["position"]),
            heading: f(&v["heading"]),
            look: Look::Vehicle(render::vehicle_colour(
                kind,
                v["crashed"].as_bool().unwrap(),
            )),
        });
    }
    out
}

/// The id's road and screen keys, drawing a scene's bodies through a view.
enum Road {
    Highway(HighwayEnv),
    Scenario(AnyScenarioEnv),
}

impl Road {
    fn of(env_id: &str) -> Road {
        match env_id {
            "highway-v0" | "highway-fast-v0" => {
                let config = HighwayConfig::for_env_id(env_id).unwrap();
                Road::Highway(HighwayEnv::new(config).unwrap())
            }
            id => Road::Scenario(AnyScenarioEnv::new(id, &json!({}), 0).unwrap()),
        }
    }

    fn screen(&self) -> View {
        let keys = match self {
            Road::Highway(env) => {
                let c = env.config();
                return View {
                    width: c.screen_width,
                    height: c.screen_height,
                    scaling: c.scaling,
                    centering_position: c.centering_position,
                };
            }
            Road::Scenario(env) => env.config_json(),
        };
        View {
            width: keys["screen_width"].as_u64().unwrap() as u32,
            height: keys["screen_height"].as_u64().unwrap() as u32,
            scaling: f(&keys["scaling"]),
            centering_position: point(&keys["centering_position"]),
        }
    }

    fn draw(&self, view: &View, observer: [f64; 2], bodies: &[Body]) -> Frame {
        match self {
            Road::Highway(env) => render::draw(view, observer, env.road().network.lanes(), bodies),
            Road::Scenario(env) => {
                let lanes = env.world().network.lanes_with_ids().map(|(_, l)| l);
                render::draw(view, observer, lanes, bodies)
            }
        }
    }
}

/// The pixels where two pictures differ.
fn differences(ours: &Frame, theirs: &Frame) -> usize {
    assert_eq!((ours.width, ours.height), (theirs.width, theirs.height));
    ours.pixels
        .chunks(3)
        .zip(theirs.pixels.chunks(3))
        .filter(|(a, b)| a != b)
        .count()
}

#[test]
fn every_recorded_picture_is_drawn_pixel_for_pixel() {
    let mut ids: Vec<PathBuf> = std::fs::read_dir(frames_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("frames.json").exists())
        .collect();
    ids.sort();
    assert!(ids.len() >= 6, "{} recorded ids", ids.len());
    let mut checked = 0;
    let mut failures = Vec::new();
    for dir in ids {
        let meta: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("frames.json")).unwrap())
                .unwrap();
        let env_id = meta["env_id"].as_str().unwrap();
        let road = Road::of(env_id);
        let mut screen = road.screen();
        // A recording made at another scale (wide lines) says so.
        if let Some(scaling) = meta.pointer("/config/scaling").and_then(Value::as_f64) {
            screen.scaling = scaling;
        }
        let obs = &meta["observation"];
        let gray_view = View {
            width: obs["observation_shape"][0].as_u64().unwrap() as u32,
            height: obs["observation_shape"][1].as_u64().unwrap() as u32,
            scaling: obs.get("scaling").map_or(screen.scaling, f),
            centering_position: obs
                .get("centering_position")
                .map_or(screen.centering_position, point),
        };
        let weights = [0, 1, 2].map(|i| f(&obs["weights"][i]));
        for frame in meta["frames"].as_array().unwrap() {
            let name = frame["name"].as_str().unwrap();
            let bodies = bodies(frame);
            let ego = frame["ego"].as_u64().unwrap() as usize;
            let observer = point(&frame["vehicles"][ego]["position"]);
            let rgb = road.draw(&screen, observer, &bodies);
            let theirs = read_png(&dir.join(format!("{name}_rgb.png")));
            let n = differences(&rgb, &theirs);
            if n > 0 {
                failures.push(format!("{env_id} {name} rgb: {n} pixels differ"));
            }
            let gray = render::grayscale(&road.draw(&gray_view, observer, &bodies), weights);
            let theirs = read_png(&dir.join(format!("{name}_gray.png")));
            // The PNG is H x W; the observation W x H.
            let (w, h) = (gray_view.width as usize, gray_view.height as usize);
            let n = (0..w * h)
                .filter(|&i| gray[i] != theirs.pixels[((i % h) * w + i / h) * 3])
                .count();
            if n > 0 {
                failures.push(format!("{env_id} {name} gray: {n} pixels differ"));
            }
            // The reference's older pictures: zeros after the reset, then one more drawn
            // (and so nowhere zero) picture per step until the stack is full.
            let step: u64 = name.rsplit('_').next().unwrap().parse().unwrap();
            let stack = obs["stack_size"].as_u64().unwrap();
            assert_eq!(
                frame["stack_nonzero"].as_u64().unwrap(),
                step.min(stack - 1) * (w * h) as u64,
                "{env_id} {name}: the reference's stack"
            );
            checked += 1;
        }
    }
    assert!(checked >= 24, "{checked} frames checked");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// highway-env's CNN observation, as its docs configure it.
fn grayscale_config() -> Value {
    json!({"observation": {
        "type": "GrayscaleObservation",
        "observation_shape": [128, 64],
        "stack_size": 4,
        "weights": [0.2989, 0.587, 0.114],
        "scaling": 1.75,
    }})
}

/// The stack after a reset and two steps: zeros, then each picture rolled one place
/// towards the front with the newest last, each the gray levels of the picture drawn
/// through the observation's window.
fn check_stacking(mut observe: impl FnMut(Option<usize>) -> (Vec<f32>, Frame), name: &str) {
    let picture = 128 * 64;
    let gray = |frame: &Frame| -> Vec<f32> {
        render::grayscale(frame, [0.2989, 0.587, 0.114])
            .into_iter()
            .map(f32::from)
            .collect()
    };
    let (first, drawn) = observe(None);
    assert_eq!(first.len(), 4 * picture, "{name}");
    assert!(first[..3 * picture].iter().all(|&v| v == 0.0), "{name}");
    assert_eq!(first[3 * picture..], gray(&drawn)[..], "{name}");
    let (second, drawn) = observe(Some(1));
    assert_eq!(
        second[2 * picture..3 * picture],
        first[3 * picture..],
        "{name}"
    );
    assert_eq!(second[3 * picture..], gray(&drawn)[..], "{name}");
    assert!(second[..2 * picture].iter().all(|&v| v == 0.0), "{name}");
    let (third, _) = observe(Some(3));
    assert_eq!(third[picture..3 * picture], second[2 * picture..], "{name}");
    assert!(
        third
            .iter()
            .all(|&v| (0.0..=255.0).contains(&v) && v.fract() == 0.0)
    );
}

#[test]
fn the_grayscale_observation_stacks_the_pictures_of_the_window_it_is_given() {
    use rl_core::Env;
    let view = View {
        width: 128,
        height: 64,
        scaling: 1.75,
        centering_position: [0.3, 0.5],
    };
    let config = HighwayConfig::for_env_id("highway-fast-v0")
        .unwrap()
        .updated(&grayscale_config())
        .unwrap();
    let mut env = HighwayEnv::new(config).unwrap();
    assert_eq!(env.observation_space().shape(), [4, 128, 64]);
    check_stacking(
        |action| {
            let obs = match action {
                None => env.reset(Some(5)),
                Some(a) => env.step(a).unwrap().obs,
            };
            (obs, render::render_road(env.road(), env.ego_index(), &view))
        },
        "highway-fast-v0",
    );
    for id in ["roundabout-v0", "u-turn-v0"] {
        let mut env = AnyScenarioEnv::new(id, &grayscale_config(), 0).unwrap();
        let keys = env.config_json();
        let view = View {
            centering_position: point(&keys["centering_position"]),
            ..view
        };
        check_stacking(
            |action| {
                let obs = match action {
                    None => env.reset(Some(5)),
                    Some(a) => env.step(a).unwrap().obs,
                };
                let frame = render::render_world_view(env.world(), env.ego_index(), &view);
                (obs, frame)
            },
            id,
        );
    }
}

#[test]
fn a_tuple_observation_is_its_parts_one_after_the_other() {
    use rl_core::{Env, Space};
    let parts = [
        json!({"type": "Kinematics"}),
        grayscale_config()["observation"].clone(),
        json!({"type": "TimeToCollision", "horizon": 5}),
    ];
    let tuple = json!({"observation": {"type": "TupleObservation", "observation_configs": parts}});
    let alone = |part: &Value| json!({ "observation": part });
    // highway-v0: each part's observation from an env observing it alone.
    let highway = |config: &Value| {
        let config = HighwayConfig::for_env_id("highway-v0")
            .unwrap()
            .updated(config)
            .unwrap();
        HighwayEnv::new(config).unwrap()
    };
    let mut whole = highway(&tuple);
    let mut singles: Vec<HighwayEnv> = parts.iter().map(|p| highway(&alone(p))).collect();
    let sizes: Vec<usize> = singles
        .iter()
        .map(|e| e.observation_space().shape().iter().product())
        .collect();
    assert_eq!(
        whole.observation_space().shape(),
        [sizes.iter().sum::<usize>()]
    );
    for t in 0..4 {
        let (obs, expected): (Vec<f32>, Vec<f32>) = if t == 0 {
            let expected = singles.iter_mut().flat_map(|e| e.reset(Some(8))).collect();
            (whole.reset(Some(8)), expected)
        } else {
            let expected = singles
                .iter_mut()
                .flat_map(|e| e.step(t % 5).unwrap().obs)
                .collect();
            (whole.step(t % 5).unwrap().obs, expected)
        };
        assert_eq!(obs.len(), expected.len());
        assert!(
            obs.iter()
                .zip(&expected)
                .all(|(a, b)| a == b || (a.is_nan() && b.is_nan())),
            "step {t}"
        );
        assert!(whole.observation_space().contains(&obs) || obs.iter().any(|v| v.is_nan()));
    }
    // A scenario, with a tuple inside the tuple.
    let nested = json!({"observation": {"type": "TupleObservation", "observation_configs": [
        {"type": "TupleObservation", "observation_configs": [parts[0].clone()]},
        parts[1].clone(),
    ]}});
    let mut whole = AnyScenarioEnv::new("roundabout-v0", &nested, 0).unwrap();
    let mut singles: Vec<AnyScenarioEnv> = parts[..2]
        .iter()
        .map(|p| AnyScenarioEnv::new("roundabout-v0", &alone(p), 0).unwrap())
        .collect();
    for t in 0..3 {
        let (obs, expected): (Vec<f32>, Vec<f32>) = if t == 0 {
            let expected = singles.iter_mut().flat_map(|e| e.reset(Some(2))).collect();
            (whole.reset(Some(2)), expected)
        } else {
            let expected = singles
                .iter_mut()
                .flat_map(|e| e.step(1).unwrap().obs)
                .collect();
            (whole.step(1).unwrap().obs, expected)
        };
        assert_eq!(obs, expected, "roundabout step {t}");
    }
    // Each part is checked as it would be alone, and the list must not be empty.
    let bad = json!({"observation": {"type": "TupleObservation", "observation_configs": [
        {"type": "Kinematics", "vehicles_count": 0}]}});
    let err = AnyScenarioEnv::new("merge-v0", &bad, 0)
        .unwrap_err()
        .to_string();
    assert!(err.contains("vehicles_count"), "{err}");
    let empty = json!({"observation": {"type": "TupleObservation", "observation_configs": []}});
    let err = HighwayConfig::highway_v0()
        .updated(&empty)
        .unwrap_err()
        .to_string();
    assert!(err.contains("observation_configs"), "{err}");
    let grid = json!({"observation": {"type": "TupleObservation", "observation_configs": [
        {"type": "OccupancyGrid"}]}});
    assert!(AnyScenarioEnv::new("merge-v0", &grid, 0).is_err());
    assert!(HighwayConfig::highway_v0().updated(&grid).is_ok());
}

#[test]
fn the_ego_is_drawn_in_its_colour_where_the_camera_puts_it() {
    use rl_core::Env;
    let mut env = HighwayEnv::new(HighwayConfig::highway_fast_v0()).unwrap();
    env.reset(Some(1));
    let frame = render::render(&env);
    assert_eq!((frame.width, frame.height), (600, 150));
    // The ego's centre sits at (0.3 w, 0.5 h).
    assert_eq!(frame.pixel(180, 75), render::EGO_COLOR);
    assert!(frame.pixels.chunks(3).any(|p| p == render::TRAFFIC_COLOR));
    assert!(frame.pixels.chunks(3).any(|p| p == render::WHITE));
    let png = frame.to_png().unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let mut gif = render::GifRecorder::new();
    gif.capture(&env);
    env.step(1).unwrap();
    gif.capture(&env);
    let bytes = gif.to_gif(2.0).unwrap();
    assert_eq!(&bytes[..6], b"GIF89a");
    assert!(render::GifRecorder::new().to_gif(2.0).is_err());
}

#[test]
fn a_scenario_s_curved_lanes_are_marked_along_their_sides_and_its_ego_centred() {
    let env = AnyScenarioEnv::new("roundabout-v0", &serde_json::json!({}), 0).unwrap();
    let frame = env.render();
    assert_eq!((frame.width, frame.height), (600, 600));
    // roundabout-v0 centres the ego at (0.5 w, 0.6 h).
    let ego = &env.world().vehicles[env.ego_index()];
    assert_eq!(
        frame.pixel(300, 360),
        render::EGO_COLOR,
        "{:?}",
        ego.position
    );
    // The pixels of every lane and body against the reference's are checked in
    // tests/frames.rs; here, that the ring's stripes are drawn at all.
    assert!(
        frame
            .pixels
            .chunks(3)
            .filter(|p| *p == render::WHITE)
            .count()
            > 500
    );
    // merge's obstacle, at the end of the ramp, is drawn where it is when in view.
    let config =
        serde_json::json!({"screen_width": 1200, "scaling": 2, "centering_position": [0.1, 0.5]});
    let merge = AnyScenarioEnv::new("merge-v0", &config, 0).unwrap();
    let (ego, obstacle) = (
        &merge.world().vehicles[merge.ego_index()],
        &merge.world().objects[0],
    );
    let px = [
        120.0 + (obstacle.position[0] - ego.position[0]) * 2.0,
        75.0 + (obstacle.position[1] - ego.position[1]) * 2.0,
    ];
    assert!(px[0] < 1200.0 && px[1] < 150.0, "{px:?}");
    assert_eq!(
        merge.render().pixel(px[0] as u32, px[1] as u32),
        render::OBSTACLE_COLOR
    );
}
