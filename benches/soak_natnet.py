"""Soak run, loopback only and bounded in time: a NatNet replay server sends 240 frames per
second (a SIMULATED walker take, repeated) to the NatNet client, which feeds the runtime,
as Motive does: unicast to the client that connected, which keeps it alive (default), or
multicast (`--mode multicast`: a group joined and sent on 127.0.0.1 with TTL 0);
mode events go out as UDP JSON to a local receiver. The replay server runs in a process of
its own, as Motive is another machine: as a thread it shared the interpreter lock with the
classifier and its pacing loop delayed the frames being measured. Reports frames sent and received,
dropped frames, per-frame latency p50/p99/max, budget misses, and the process's memory at
the start and the end. Writes results/soak.json.

    python benches/soak_natnet.py [--minutes 10] [--mode unicast|multicast] [--quick]
"""

from __future__ import annotations

import argparse
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from _common import rss_mb, write
from gaitrt.features import live_config
from gaitrt.sources.natnet_client import NatNetSource
from gaitrt.sources import write_motive_csv
from gaitrt.sinks import UdpSink
from gaitrt.model import bundled_model_path
from gaitrt.runtime import Classifier
from gaitrt.simulate import Realism, simulate


SENDER = """
import signal, sys
from gaitrt.sources import read_recording
from gaitrt.sources.natnet_replay import NatNetReplay
server = NatNetReplay(read_recording(sys.argv[1]), version=(4, 1), multicast=sys.argv[3] if sys.argv[3] != "none" else None)
def stop(*_):
    print(server.sent, flush=True)
    server.close()
    sys.exit(0)
signal.signal(signal.SIGTERM, stop)
print(server.port, flush=True)
sys.stdin.readline()  # go: the client has connected and warmed up
server.serve(realtime=True, repeat=int(sys.argv[2]))
stop()
"""


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--mode", choices=["unicast", "multicast"], default="unicast")
    ap.add_argument("--quick", action="store_true", help="20 seconds")
    args = ap.parse_args()
    seconds = 20.0 if args.quick else args.minutes * 60
    take, _ = simulate("stand 3s, walk 15s, jog 10s, walk 10s, stand 4s, squat 6s, walk 12s", rate_hz=240.0, realism=Realism(noise_mm=1.0, gaps=6, seed=9), heading_deg=None)
    repeat = int(np.ceil(seconds / (take.duration_s + 1 / 240)))
    tmp = tempfile.TemporaryDirectory()
    take_file = write_motive_csv(take, Path(tmp.name) / "soak.csv")
    group = "239.255.42.96" if args.mode == "multicast" else "none"
    sender = subprocess.Popen([sys.executable, "-c", SENDER, str(take_file), str(repeat), group], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    client = NatNetSource("127.0.0.1", int(sender.stdout.readline()), local="127.0.0.1", idle_s=2.0)  # unicast or multicast: as the server announces
    receiver = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    receiver.bind(("127.0.0.1", 0))
    receiver.settimeout(0.5)
    received_events: list[float] = []

    def receive():
        while True:
            try:
                data = receiver.recv(4096)
            except socket.timeout:
                if sender.poll() is not None:
                    return
                continue
            received_events.append(time.time())
            del data

    sink = UdpSink(f"udp://127.0.0.1:{receiver.getsockname()[1]}")
    classifier = Classifier(bundled_model_path(), config=live_config("y"), input_rate_hz=240.0)
    classifier.warmup()
    listener = threading.Thread(target=receive)
    memory = [(0.0, rss_mb())]
    start = time.perf_counter()
    sender.stdin.write("go\n")
    sender.stdin.flush()
    listener.start()
    frames = events = 0
    last_t = -1.0
    late = 0
    for frame in client.frames():
        if frame.t <= last_t:
            late += 1  # out of order on the wire: dropped, as the runtime needs increasing time
            continue
        last_t = frame.t
        p = classifier.push_frame(frame)
        frames += 1
        if p.event is not None:
            sink(p)
            events += 1
        if frames % (240 * 60) == 0:
            memory.append((time.perf_counter() - start, rss_mb()))
        if time.perf_counter() - start > seconds:
            break
    sender.terminate()
    sent = int(sender.stdout.readline() or 0)
    sender.wait(5)
    tmp.cleanup()
    listener.join(5)
    memory.append((time.perf_counter() - start, rss_mb()))
    lat = classifier.latency.summary()
    result = {
        "seconds": time.perf_counter() - start, "rate_hz": 240.0, "frames_sent": sent, "frames_classified": frames, "out_of_order": late,
        "dropped": max(0, sent - frames - late - client.dropped), "unparsed_packets": client.dropped, "events_sent": events, "events_received": len(received_events),
        "latency": lat, "memory_mb": memory, "stream": "SIMULATED walker take at 240 Hz, repeated", "mode": args.mode,
    }
    print(f"{result['seconds']:.0f} s: sent {sent} frames, classified {frames}, dropped {result['dropped']}; events {events} sent, {len(received_events)} received")
    print(f"latency per frame p50 {lat['p50_ms']:.3f} ms, p99 {lat['p99_ms']:.3f} ms, max {lat['max_ms']:.3f} ms; budget {lat['budget_ms']:.2f} ms, misses {lat['misses']}")
    print(f"memory: {memory[0][1]:.0f} MB at start, {memory[-1][1]:.0f} MB at the end")
    print(f"wrote {write(('soak_quick' if args.quick else 'soak') + ('' if args.mode == 'unicast' else '_multicast'), result)}")


if __name__ == "__main__":
    main()
