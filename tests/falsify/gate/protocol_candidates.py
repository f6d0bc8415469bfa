"""Misbehaving external candidates for the step protocol's tests (standard library only).

    python protocol_candidates.py MODE [LOG]

Every mode answers the scenario and the steps the way its name says; the
controls it sends are zeros.  ``record`` appends every line it receives to
LOG and behaves.
"""

from __future__ import annotations

import json
import sys
import time

MODES = ("record", "silent", "old-version", "wrong-step", "array", "error", "bad-shape", "flood", "stubborn",
         "blank-lines", "bad-goals")


def send(text: str) -> None:
    sys.stdout.write(text + "\n")
    sys.stdout.flush()


def main(mode: str, log: str | None) -> int:
    n = 0
    for line in sys.stdin:
        if log:
            with open(log, "a", encoding="utf-8") as f:
                f.write(line)
        message = json.loads(line)
        if message["type"] == "scenario":
            n = len(message["scenario"]["agents"])
            if mode == "silent":
                time.sleep(3600)
            schema = "step-protocol/0" if mode == "old-version" else "step-protocol/1"
            send(json.dumps({"schema": schema, "type": "ready"}))
        elif message["type"] == "step":
            step = message["step"]
            decision = {"type": "decision", "step": step + (mode == "wrong-step"), "controls": [[0.0, 0.0]] * n}
            if mode == "array":
                send("[1, 2]")
            elif mode == "error":
                send(json.dumps({"type": "error", "message": "no licence for the solver"}))
            elif mode == "bad-shape":
                send(json.dumps({**decision, "controls": [[0.0, 0.0, 0.0]] * n}))
            elif mode == "bad-goals":
                send(json.dumps({**decision, "goals": "north"}))
            elif mode == "flood":
                sys.stdout.write("x" * 5000)
                sys.stdout.flush()
                time.sleep(3600)
            else:
                if mode == "blank-lines":
                    send("")
                    send("   ")
                send(json.dumps(decision))
        elif message["type"] == "end" and mode == "stubborn":
            time.sleep(3600)
        elif message["type"] == "end":
            return 0
    if mode == "stubborn":
        time.sleep(3600)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else None))
