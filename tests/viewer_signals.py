"""Run by test_viewer.py under xvfb-run: SIGINT and SIGTERM sent to the idle viewer."""
import json
import os
import signal
import threading
import time

from lsao_gl.viewer.app import Viewer

facts = {}
# What the viewer must restore: the handlers it found (a shell's background job starts with
# SIGINT ignored, and then Python installs no KeyboardInterrupt handler of its own).
before = (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM))
for sig in (signal.SIGINT, signal.SIGTERM):
    v = Viewer(None, (160, 100), visible=True, preset="low" if sig == signal.SIGTERM else None)
    if sig == signal.SIGTERM:
        s = v.renderer.settings
        facts["preset_low"] = [s.directions, s.line_spacing, s.sample_spacing, s.stack_capacity]
    sent = []

    def send(sig=sig):
        sent.append(time.perf_counter())
        os.kill(os.getpid(), sig)

    threading.Timer(1.0, send).start()       # by then the viewer sleeps in wait_events
    status = v.run()
    facts[sig.name] = [status, time.perf_counter() - sent[0]]
    v.close()
facts["handlers_restored"] = (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
print("FACTS " + json.dumps(facts))
