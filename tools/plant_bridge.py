#!/usr/bin/python3
"""The plant side of the sapps plant protocol, version 1 (docs/plant-protocol.md).

sapps sends one JSON object per line (hello, reset, step, stop, close); this bridge answers each with
one JSON object per line. Standard library only.

Back ends:
  --backend sim        the hover simulation of envs/quadcopter/quadcopter_env.cpp, same RNG (core/rng.hpp), same
                       arithmetic: a seeded sim gives the C++ QuadcopterEnv's trajectory.
  --backend crazyflie  a Crazyflie 2.1 through cflib (imported only here), as the thesis flew it
                       (R§7.3). Not tested in CI: needs the radio and the drone.

Transport: stdin/stdout by default (sapps spawns the bridge), or --tcp PORT to listen on
--host:PORT (PORT 0 picks a free one); the bridge prints {"listening": PORT} on stdout once it
listens, serves one connection, and exits when it ends.

Fault injection (sim back end, for tests): --die-after N, --delay-ms D, --garbage-after N,
--protocol V. --log FILE appends every command received (and watchdog / EOF events) to FILE.

Safety: if no command arrives within --watchdog-s while flying, or the link ends, the plant stops
safely by itself (lands).

  /usr/bin/python3 tools/plant_bridge.py --backend sim --seed 10
  /usr/bin/python3 tools/plant_bridge.py --backend crazyflie --uri radio://0/100/2M/E7E7E7E701 --tcp 5555
"""
import argparse
import json
import math
import os
import select
import socket
import sys
import time

PROTOCOL = 1
MASK = (1 << 64) - 1


class Rng:
    """core/rng.hpp: xoshiro256** seeded by SplitMix64 from (seed, stream), Box-Muller normals."""

    def __init__(self, seed, stream):
        sm = (seed ^ (0xD1B54A32D192ED03 * (stream + 1))) & MASK
        self.s = []
        for _ in range(4):
            sm = (sm + 0x9E3779B97F4A7C15) & MASK
            z = sm
            z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
            z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
            self.s.append(z ^ (z >> 31))
        self.spare = None

    @staticmethod
    def _rotl(x, k):
        return ((x << k) | (x >> (64 - k))) & MASK

    def next_u64(self):
        s = self.s
        result = (self._rotl((s[1] * 5) & MASK, 7) * 9) & MASK
        t = (s[1] << 17) & MASK
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = self._rotl(s[3], 45)
        return result

    def uniform(self, lo=0.0, hi=1.0):
        u = (self.next_u64() >> 11) * 2.0**-53
        return lo + (hi - lo) * u

    def normal(self):
        if self.spare is not None:
            x, self.spare = self.spare, None
            return x
        r = math.sqrt(-2.0 * math.log(((self.next_u64() >> 11) + 1) * 2.0**-53))
        t = 6.283185307179586 * self.uniform()
        self.spare = r * math.sin(t)
        return r * math.cos(t)


class SimHover:
    """envs/quadcopter/quadcopter_env.cpp, line for line (env index 0: streams (seed, 0) and (seed, 1))."""

    name = "sim-hover"

    def __init__(self, a):
        self.a = a
        self.dyn = Rng(a.seed, 0)
        self.sensor = Rng(a.seed, 1)
        self.flying = False

    def spaces(self):
        b = self.a.bound
        low, high = (-b, b) if self.a.announce_action_box is None else self.a.announce_action_box
        return ({"shape": [2], "low": [None, -b], "high": [None, b], "dtype": "float64"},
                {"shape": [1], "low": [low], "high": [high], "dtype": "float64"})

    def reset(self, seed):
        a = self.a
        if seed is not None:
            self.dyn, self.sensor = Rng(seed, 0), Rng(seed, 1)
        s = a.initial_spread
        self.z = a.initial_height + self.dyn.uniform(-s, s)
        self.v = 0.0
        self.last = 0.0
        self.active = 0.0
        self.pending = []
        self.steps = 0
        self.flying = True
        return self.observe()

    def follow(self, c, h):
        if h <= 0:
            return
        tau = self.a.tau
        if tau <= 0:
            self.z += c * h
            self.v = c
            return
        e = math.exp(-h / tau)
        self.z += c * h + (self.v - c) * tau * (1 - e)
        self.v = c + (self.v - c) * e

    def step(self, action):
        a = self.a
        u = min(max(action[0], -a.bound), a.bound)
        if a.realistic:
            self.pending.append(u)
            if len(self.pending) > a.delay_steps:
                self.follow(self.active, a.latency)
                self.active = self.pending.pop(0)
                self.follow(self.active, a.dt - a.latency)
            else:
                self.follow(self.active, a.dt)
        else:
            self.z = self.z + u * a.dt
            self.v = u
            self.active = u
        self.z = max(self.z, a.floor)
        if a.process_spread > 0:
            self.z += self.dyn.uniform(-a.process_spread, a.process_spread)
        self.last = u
        self.steps += 1
        reward = -abs(self.z - a.target)
        terminated = self.z >= a.target + a.ceiling_margin
        truncated = self.steps >= a.max_steps
        obs, info = self.observe()
        return obs, reward, terminated, truncated, info

    def observe(self):
        a = self.a
        sigma = a.sensor_sigma
        measured = self.z + sigma * self.sensor.normal() if sigma > 0 else self.z
        info = {"height": self.z, "measured_height": measured, "height_error": self.z - a.target,
                "velocity": self.v, "command": self.last, "active_command": self.active}
        return [measured, self.last], info

    def stop(self, reason):
        self.flying = False  # a simulated landing is instant

    def close(self):
        self.flying = False


class CrazyflieHover:
    """A Crazyflie 2.1 with a Flow deck, as in the thesis (R§7.3): take off to 0.1 m, vertical
    velocity set-points through cflib's MotionCommander (which streams send_hover_setpoint at its
    own rate, so the drone never goes without set-points), altitude from the stateEstimate.z log
    variable, land at 0.5 m/s to stop, send_stop_setpoint (motors off) on an attitude fault."""

    name = "crazyflie"

    def __init__(self, a):
        import cflib.crtp  # lazily: the sim back end must run without cflib
        from cflib.crazyflie import Crazyflie
        from cflib.crazyflie.log import LogConfig
        from cflib.crazyflie.syncCrazyflie import SyncCrazyflie
        from cflib.positioning.motion_commander import MotionCommander
        self.a, self.MotionCommander = a, MotionCommander
        cflib.crtp.init_drivers()
        self.scf = SyncCrazyflie(a.uri, cf=Crazyflie(rw_cache="./cache"))
        self.scf.open_link()
        self.z, self.roll, self.pitch = 0.0, 0.0, 0.0
        log = LogConfig(name="hover", period_in_ms=a.log_period_ms)
        for var in ("stateEstimate.z", "stabilizer.roll", "stabilizer.pitch"):
            log.add_variable(var, "float")
        log.data_received_cb.add_callback(self._on_log)
        self.scf.cf.log.add_config(log)
        log.start()
        self.mc, self.flying = None, False

    def _on_log(self, timestamp, data, logconf):
        self.z, self.roll, self.pitch = data["stateEstimate.z"], data["stabilizer.roll"], data["stabilizer.pitch"]

    spaces = SimHover.spaces

    def reset(self, seed):  # the seed means nothing to a real drone
        self.stop("reset")
        time.sleep(2.0)
        self.mc = self.MotionCommander(self.scf, default_height=self.a.initial_height)
        self.mc.take_off(height=self.a.initial_height, velocity=0.2)
        time.sleep(1.0)
        self.flying, self.steps, self.t_next = True, 0, time.monotonic()
        return [self.z, 0.0], {"height": self.z}

    def step(self, action):
        a = self.a
        u = min(max(action[0], -a.bound), a.bound)
        self.mc.start_linear_motion(0.0, 0.0, u, rate_yaw=0.0)
        self.t_next += a.dt  # a fixed rate: the period is measured from the previous step's start
        time.sleep(max(0.0, self.t_next - time.monotonic()))
        self.t_next = max(self.t_next, time.monotonic())
        self.steps += 1
        z = self.z
        info = {"height": z, "roll": self.roll, "pitch": self.pitch}
        terminated = False
        if not (-90 < self.roll < 90 and -60 < self.pitch < 60):
            self.motors_off()
            terminated = True
        elif z >= a.target + a.ceiling_margin:
            self.stop("ceiling")
            terminated = True
        truncated = self.steps >= a.max_steps and not terminated
        if truncated:
            self.stop("end of episode")
        return [z, u], -abs(z - a.target), terminated, truncated, info

    def stop(self, reason):
        if self.flying and self.mc is not None:
            self.mc.land(velocity=0.5)
            time.sleep(3.0)
        self.mc, self.flying = None, False

    def motors_off(self):
        # The MotionCommander's thread re-sends hover set-points: end it first (cflib has no public call).
        thread = getattr(self.mc, "_thread", None)
        if thread is not None:
            thread.stop()
        self.scf.cf.commander.send_stop_setpoint()
        self.mc, self.flying = None, False

    def close(self):
        self.stop("close")
        self.motors_off()
        self.scf.close_link()


class LineIO:
    """Lines over two file descriptors, with a timeout on every read."""

    def __init__(self, rfd, wfd):
        self.rfd, self.wfd, self.buf = rfd, wfd, b""

    def read_line(self, timeout):
        """The next line; None on timeout; "" at EOF."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while b"\n" not in self.buf:
            left = None if deadline is None else max(0.0, deadline - time.monotonic())
            if not select.select([self.rfd], [], [], left)[0]:
                return None
            chunk = os.read(self.rfd, 65536)
            if not chunk:
                return ""
            self.buf += chunk
        line, self.buf = self.buf.split(b"\n", 1)
        return line.decode("utf-8", "replace") + "\n"

    def write_line(self, text):
        data = (text + "\n").encode()
        while data:
            data = data[os.write(self.wfd, data):]


def serve(io, plant, a, log):
    steps_answered = 0
    while True:
        line = io.read_line(a.watchdog_s if plant.flying else None)
        if line is None:  # nothing from sapps for too long while flying
            log("watchdog")
            plant.stop("watchdog")
            continue
        if line == "":
            log("eof")
            plant.stop("link closed")
            return
        try:
            msg = json.loads(line)
            cmd, mid = msg["cmd"], msg.get("id")
        except (ValueError, KeyError, TypeError):
            log("bad-line")
            io.write_line(json.dumps({"id": None, "ok": False, "error": "not a command: " + line.strip()[:80]}))
            continue
        log(cmd)
        reply = {"id": mid, "ok": True}
        try:
            if cmd == "hello":
                obs_space, act_space = plant.spaces()
                reply.update(protocol=a.protocol, plant=plant.name, observation_space=obs_space,
                             action_space=act_space, rate_hz=1.0 / a.dt,
                             max_steps=a.max_steps if a.announce_max_steps is None else a.announce_max_steps)
            elif cmd == "reset":
                obs, info = plant.reset(msg.get("seed"))
                reply.update(obs=obs, info=info)
                t_next = time.monotonic()
            elif cmd == "step":
                if a.die_after is not None and steps_answered >= a.die_after:
                    os._exit(3)  # the plant dies without a word
                if not plant.flying:
                    raise RuntimeError("not flying: reset first")
                action = msg["action"]
                if not (isinstance(action, list) and len(action) == 1 and isinstance(action[0], (int, float))):
                    raise RuntimeError("action must be a list of 1 number")
                obs, reward, terminated, truncated, info = plant.step([float(action[0])])
                if terminated or truncated:
                    plant.stop("end of episode")
                reply.update(obs=obs, reward=reward, terminated=terminated, truncated=truncated, info=info)
                if a.realtime and a.backend == "sim":
                    t_next += a.dt
                    time.sleep(max(0.0, t_next - time.monotonic()))
                if a.delay_ms:
                    time.sleep(a.delay_ms / 1000.0)
                steps_answered += 1
                if a.garbage_after is not None and steps_answered > a.garbage_after:
                    io.write_line('{"id": %s, "ok": tru' % mid)  # a malformed line
                    continue
            elif cmd == "stop":
                plant.stop(msg.get("reason", ""))
            elif cmd == "close":
                plant.close()
                io.write_line(json.dumps(reply, allow_nan=False))
                return
            else:
                raise RuntimeError("unknown command '%s'" % cmd)
        except Exception as e:  # the plant refuses the command, and says why
            reply = {"id": mid, "ok": False, "error": str(e)}
        io.write_line(json.dumps(reply, allow_nan=False))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--backend", choices=["sim", "crazyflie"], default="sim")
    p.add_argument("--tcp", type=int, metavar="PORT", help="listen on PORT instead of stdin/stdout (0: any)")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--log", metavar="FILE", help="append every command received to FILE")
    p.add_argument("--watchdog-s", type=float, default=1.0, help="stop if no command for this long while flying")
    # The task (defaults: QuadcopterConfig's).
    p.add_argument("--seed", type=int, default=10)
    p.add_argument("--dt", type=float, default=0.1)
    p.add_argument("--max-steps", type=int, default=100)
    p.add_argument("--target", type=float, default=1.0)
    p.add_argument("--ceiling-margin", type=float, default=1.5)
    p.add_argument("--floor", type=float, default=-0.01)
    p.add_argument("--initial-height", type=float, default=0.1)
    p.add_argument("--initial-spread", type=float, default=0.01)
    p.add_argument("--bound", type=float, default=0.2)
    p.add_argument("--process-spread", type=float, default=0.01)
    p.add_argument("--sensor-sigma", type=float, help="Gaussian noise on the observed z (m); default 0, or 0.01 with --realistic")
    p.add_argument("--realistic", action="store_true", help="delay, latency and lag as QuadcopterConfig::Realistic")
    p.add_argument("--tau", type=float, default=0.3, help="realistic: velocity time constant (s)")
    p.add_argument("--delay-steps", type=int, default=0)
    p.add_argument("--latency", type=float, default=0.004, help="realistic: radio latency (s)")
    p.add_argument("--realtime", action="store_true", help="sim: each step takes dt of wall time")
    # Crazyflie.
    p.add_argument("--uri", default=os.environ.get("CFLIB_URI", "radio://0/100/2M/E7E7E7E701"))
    p.add_argument("--log-period-ms", type=int, default=100)
    # Fault injection.
    p.add_argument("--die-after", type=int, metavar="N", help="exit (code 3) when step N+1 arrives")
    p.add_argument("--delay-ms", type=float, default=0, metavar="D", help="answer every step D ms late")
    p.add_argument("--garbage-after", type=int, metavar="N", help="answer step N+1 onwards with a malformed line")
    p.add_argument("--protocol", type=int, default=PROTOCOL, help="protocol version to announce")
    p.add_argument("--announce-action-box", type=float, nargs=2, metavar=("LOW", "HIGH"),
                   help="announce this action box in hello (a plant that lies about its spaces)")
    p.add_argument("--announce-max-steps", type=float, metavar="N",
                   help="announce this episode length in hello (e.g. 1e10, beyond an int)")
    a = p.parse_args()
    if a.sensor_sigma is None:  # QuadcopterConfig: noise.sensor_sigma = 0, realistic.sensor_sigma = 0.01
        a.sensor_sigma = 0.01 if a.realistic else 0.0

    log_file = open(a.log, "a", buffering=1) if a.log else None

    def log(event):
        if log_file:
            log_file.write(event + "\n")

    plant = CrazyflieHover(a) if a.backend == "crazyflie" else SimHover(a)
    try:
        if a.tcp is None:
            serve(LineIO(sys.stdin.fileno(), sys.stdout.fileno()), plant, a, log)
        else:
            server = socket.create_server((a.host, a.tcp))
            print(json.dumps({"listening": server.getsockname()[1]}), flush=True)
            conn, _ = server.accept()
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            serve(LineIO(conn.fileno(), conn.fileno()), plant, a, log)
            conn.close()
    except (BrokenPipeError, ConnectionResetError):
        log("hung-up")
    finally:
        plant.stop("bridge exit")


if __name__ == "__main__":
    main()
