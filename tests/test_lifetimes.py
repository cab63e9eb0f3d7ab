"""No leaks over many frames with resizes and settings changes; temporal stability."""
import gc
import os


from lsao_gl.render.renderer import MODES, Renderer
from lsao_gl.render import Camera, courtyard
from lsao_gl.bench.stability import frame_to_frame_change, moving_frames

def live_gl_objects() -> dict:
    """Live GL names per kind, counted by the GL itself (a leaked texture that Python has
    forgotten still counts): glIs* over every name below a freshly generated one."""
    import ctypes
    from lsao_gl import glstate
    gl = glstate.gl_library()
    gc.collect()
    counts = {}
    for kind, gen, delete, alive in (("textures", gl.glGenTextures, gl.glDeleteTextures, gl.glIsTexture),
                                     ("buffers", gl.glGenBuffers, gl.glDeleteBuffers, gl.glIsBuffer),
                                     ("framebuffers", gl.glGenFramebuffers, gl.glDeleteFramebuffers, gl.glIsFramebuffer),
                                     ("vertex arrays", gl.glGenVertexArrays, gl.glDeleteVertexArrays, gl.glIsVertexArray),
                                     ("samplers", gl.glGenSamplers, gl.glDeleteSamplers, gl.glIsSampler)):
        probe = ctypes.c_uint()
        gen(1, ctypes.byref(probe))
        counts[kind] = sum(1 for name in range(1, probe.value + 64) if name != probe.value and alive(name))
        delete(1, ctypes.byref(probe))
    counts["programs"] = sum(1 for name in range(1, 4096) if gl.glIsProgram(name))
    return counts


def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2 ** 20


def test_500_frames_with_resizes_and_settings_changes_do_not_leak(ctx):
    scene = courtyard()
    camera = Camera.framing(scene.bounds)
    from lsao_gl import glstate
    if glstate.gl_library() is None:
        import pytest
        pytest.skip("no GL library to count objects with")
    renderer = Renderer(ctx, scene, (40, 30))
    sizes = [(40, 30), (48, 36), (33, 25)]
    counts, memory = [], []
    for frame in range(500):
        renderer.resize(sizes[frame % 3])
        if frame % 7 == 0:
            renderer.update(directions=(8, 16, 12)[frame % 3], radius=0.5 + (frame % 5) * 0.3)
        if frame % 50 == 0:
            renderer.update(guard_band=(frame // 50) % 2 * 4, use_normals=frame % 100 == 0)
        camera.orbit(1.0, 0.0)
        renderer.render(camera, MODES[frame % len(MODES)])
        if frame in (99, 99 + 44 * len(MODES)):     # the same display mode (its outputs) at both
            counts.append(live_gl_objects())
            memory.append(rss_mb())
    renderer.release()
    assert counts[1] == counts[0], counts                  # the count of live GL objects is flat
    assert memory[1] - memory[0] < 40.0, memory           # and the process memory (MB) too
    after = live_gl_objects()
    assert all(after[k] < counts[0][k] for k in ("textures", "buffers", "framebuffers", "programs"))


def test_lsao_is_steadier_than_per_pixel_jitter_under_a_moving_camera(ctx):
    from lsao_gl.bench.baselines import HBAOPass
    from lsao_gl.lsao_pass import LSAOPass
    frames, proj = moving_frames(size=(64, 48), frames=4)
    lsao = frame_to_frame_change(ctx, LSAOPass, frames, proj, directions=16)
    hbao = frame_to_frame_change(ctx, HBAOPass, frames, proj, directions=8, steps=8)
    # measured at 96x72: LSAO mean 0.0013, HBAO 0.0085 (docs/stability.md)
    assert lsao["mean"] < 0.005 and lsao["mean"] < 0.5 * hbao["mean"]


def test_numpy_api_calls_do_not_leak(ctx, demo_frame):
    # Each call's pass compiles into a library of its own and releases it (an empty library
    # passed to a pass was once ignored for being falsy, and its private one never freed).
    import lsao_gl
    from lsao_gl import glstate
    if glstate.gl_library() is None:
        return
    lsao_gl.ambient_obscurance(demo_frame.depth, demo_frame.projection, ctx=ctx)
    before = live_gl_objects()
    for _ in range(3):
        lsao_gl.ambient_obscurance(demo_frame.depth, demo_frame.projection, ctx=ctx)
    assert live_gl_objects() == before


def test_a_given_library_is_used_even_when_empty(ctx):
    import lsao_gl
    library = lsao_gl.ShaderLibrary(ctx)
    with lsao_gl.LSAOPass(ctx, (16, 16), shaders=library) as ao:
        assert ao.shaders is library
    library.release()


# The measurement runs in a process of its own: RSS there depends neither on what the suite's
# earlier tests left in the pool's contexts nor on glibc's per-thread malloc arenas (threads
# that allocate in parallel get arenas of their own, up to 8 per core, whose free space RSS
# counts: after the suite's first 11 files this measured 16 MB for the same work that grew
# 4.7 MB with the arenas bounded, and 24 to 34 MB with a larger upsample shader).
_POOL_SCRIPT = r"""
import json, os, threading
import lsao_gl
from lsao_gl import functional
from lsao_gl.testing import analytic

def rss_mb():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2 ** 20

if not functional.CONTEXTS.available:
    print(json.dumps({"skip": True}))
    raise SystemExit
size = (72, 56)
frame = analytic.demo_scene().render(analytic.default_camera(size), size)
depth = frame.depth[:24, :32].copy()
results = []

def call():
    results.append(lsao_gl.ambient_obscurance(depth, frame.projection).tobytes())

def round_of(threads=4):
    workers = [threading.Thread(target=call) for _ in range(threads)]
    for t in workers:
        t.start()
    for t in workers:
        t.join()

# warm up: every context the pool keeps, each with its compiled shaders, held by 8 threads at
# once so that all 8 surely compile them (threads started one after another need not overlap),
# then the allocator
held = threading.Barrier(8)

def warm():
    with functional.CONTEXTS.borrowed() as ctx:
        lsao_gl.ambient_obscurance(depth, frame.projection, ctx=ctx)
        held.wait(timeout=60)

workers = [threading.Thread(target=warm) for _ in range(8)]
for t in workers:
    t.start()
for t in workers:
    t.join()
for _ in range(4):
    round_of(8)
created, start = functional.CONTEXTS.created, rss_mb()
for _ in range(20):         # 80 threads more
    round_of()
print(json.dumps({"skip": False, "grown": rss_mb() - start, "created": functional.CONTEXTS.created - created,
                  "distinct": len(set(results))}))
"""


def test_threads_borrow_contexts_so_memory_levels_off():
    # Each worker thread used to make its own context and release it when it ended, which left
    # about 4 MB behind in the driver per thread (119.6 to 356.5 MB over 12 rounds of 4 threads,
    # without bound for a pool that keeps making threads). Threads now borrow from one pool.
    import json
    import subprocess
    import sys
    import pytest
    env = {**os.environ, "MALLOC_ARENA_MAX": "2"}
    run = subprocess.run([sys.executable, "-c", _POOL_SCRIPT], env=env, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    out = json.loads(run.stdout.strip().splitlines()[-1])
    if out["skip"]:
        pytest.skip("no EGL: each thread makes its own context (the OSMesa fallback)")
    assert out["grown"] < 24.0, out["grown"]       # measured 4.0 to 4.7 MB (per-thread contexts: 325 MB)
    assert out["created"] == 0                     # no context made per thread
    assert out["distinct"] == 1                    # and every thread's result bit-identical
