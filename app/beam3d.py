"""3D waveform: the beam as a ribbon animating Re v(u, tau) of an eigenpair (viser).

One viser server for the app; every browser session gets its own scene and
GUI.  The page embeds the viewer with `?websocket=ws://HOST:PORT/session/ID`,
so the websocket path names the Dash session that the viewer belongs to, and
`BeamScenes.show(ID, wave, compare)` (called by the inspector callback) changes
only that session's beam.  The beam lies along x from the hinge (x = 0, the
actuated joint, with the rigid body upstream) to the free end (x = 1); it
deflects in y; its width (z) follows the chosen aspect ratio; the oncoming
flow is drawn upstream, streaming in +x.  An end body (a fin, app.endbody) is drawn at the
free end as a plate along the beam's tangent there (fin_plate).

Instead of an eigenpair's travelling wave, a session can be shown a `Shape`: one frame of a
simulated transient (app.simulate's time slider sends them one at a time), drawn still.
"""
from __future__ import annotations

import json
import logging
import re
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from solver.store import open_cache

__all__ = ["Wave", "Shape", "BeamScenes", "BeamBus", "ribbon", "SESSION_RE", "deflection", "growth_per_cycle",
           "frames", "fin_plate"]

log = logging.getLogger("app")

SESSION_RE = re.compile(r"^[0-9a-f]{32}$")
FPS = 20.0  #: frames per second pushed to a 3D view (python -m app --beam-fps)
FPS_RANGE = (0.1, 60.0)
#: after a new wave is shown, it is held still this long (drawn once) before it moves again:
#: every animation frame is drawn again in the browser, in the dashboard's main thread when
#: WebGL is software, and the dashboard is drawing the same selection's figures meanwhile
HOLD_S = 1.5
VISER_PORT_ENV = "FLUTTER_VISER_PORT"  #: environment variable: the viser port (empty: no 3D view)
BUS_FOLDER = "beams"  #: sub-folder of the app's cache folder holding the BeamBus
BUS_POLL_S = 0.03  #: how often the viser process looks for new waves from the web workers
BUS_EXPIRE_S = 24 * 3600  #: a session's wave is forgotten after this long
MAX_SESSIONS = 500
BEAM_COLOUR, COMPARE_COLOUR = (40, 110, 200), (255, 140, 20)
FIN_COLOUR = (30, 60, 120)
FIN_CHORD = (0.03, 0.3, 0.06)  #: the fin's drawn chord (of L): its least, its most, without a mass
#: viser's panel: a caption at the bottom right of the view (PANEL_GAP px from its edges); opened,
#: its "animation and overlay" folder grows it up to 60 % of the view's height (viser's cap; its
#: content scrolls beyond)
PANEL_GAP = 6
#: the camera (with viser's default vertical field of view, CAMERA_FOV_DEG): the beam, the body,
#: the flow arrows and the labels across a phone's frame (341 px of canvas), in the top part of the
#: view that the panel leaves free when opened (tests/browser/test_beam_view.py)
CAMERA_POSITION, CAMERA_LOOK_AT, CAMERA_FOV_DEG = (0.18, -2.16, 0.19), (0.1, 0.0, -0.98), 75.0
#: the labels: (scene path, text, position), anchored at their top left
LABELS = (("/flow/label", "flow Uₑ", (-0.5, 0.0, 0.2)), ("/hinge/label", "hinge (actuated joint)", (0.0, 0.0, 0.3)))


@dataclass(frozen=True)
class Wave:
    """What to draw: the mode shape f(u) (max |f| = 1) of an eigenpair, a label and the beam's
    end body (mu, j, phi) (0, 0, 0: the study's free end)."""

    u: np.ndarray
    f: np.ndarray
    omega: complex
    c: float
    label: str
    end: tuple = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Shape:
    """What to draw instead of a wave: a simulated shape v(u) at one time (a frame of a
    transient), drawn still at the display amplitude times v / peak, peak the largest |v| of
    the whole transient (so that its growth shows from frame to frame)."""

    u: np.ndarray
    v: np.ndarray
    peak: float
    label: str
    end: tuple = (0.0, 0.0, 0.0)  #: the beam's end body (mu, j, phi), as a Wave's


def wave_to_json(w: Wave | Shape | None):
    """A Wave or Shape as a JSON-able dict (None stays None)."""
    if w is None:
        return None
    if isinstance(w, Shape):
        return {"shape": True, "u": np.asarray(w.u, float).tolist(), "v": np.asarray(w.v, float).tolist(),
                "peak": float(w.peak), "label": str(w.label), "end": [float(v) for v in w.end]}
    f = np.asarray(w.f, dtype=complex)
    return {"u": np.asarray(w.u, float).tolist(), "f_re": f.real.tolist(), "f_im": f.imag.tolist(),
            "omega": [complex(w.omega).real, complex(w.omega).imag], "c": float(w.c), "label": str(w.label),
            "end": [float(v) for v in w.end]}


def wave_from_json(d) -> Wave | Shape | None:
    """The Wave or Shape of wave_to_json (ValueError/TypeError/KeyError if the dict is not one)."""
    if d is None:
        return None
    if d.get("shape"):
        u, v = np.asarray(d["u"], dtype=float), np.asarray(d["v"], dtype=float)
        if u.ndim != 1 or v.shape != u.shape:
            raise ValueError("u and v must be 1-D of equal length")
        return Shape(u, v, float(d["peak"]), str(d["label"]), _end_of(d))
    u = np.asarray(d["u"], dtype=float)
    f = np.asarray(d["f_re"], dtype=float) + 1j * np.asarray(d["f_im"], dtype=float)
    if u.ndim != 1 or f.shape != u.shape:
        raise ValueError("u and f must be 1-D of equal length")
    return Wave(u, f, complex(*map(float, d["omega"])), float(d["c"]), str(d["label"]), _end_of(d))


def _end_of(d: dict) -> tuple:
    """(mu, j, phi) of a Wave's or Shape's JSON (0, 0, 0 where it has none)."""
    end = tuple(float(v) for v in d.get("end", (0.0, 0.0, 0.0)))
    if len(end) != 3:
        raise ValueError("end must be (mu, j, phi)")
    return end


class BeamBus:
    """What a web worker hands to the 3D view when the viser server lives in another process.

    Under `python -m app --production` the dashboard runs in several worker processes and the
    single viser server in the launcher.  `show` stores the session's waves as JSON in a
    diskcache shared by path (never pickle); `BeamScenes.follow(folder)` polls it for the
    sessions that have a viewer open.  `port` is the viser port the page embeds.
    """

    def __init__(self, folder: str | Path, port: int):
        self.port = int(port)
        self._cache = open_cache(folder, 2 ** 27)

    def show(self, session: str, wave: Wave | Shape | None, compare: Wave | None = None) -> None:
        if not isinstance(session, str) or not SESSION_RE.match(session):
            return
        value = json.dumps({"seq": time.time_ns(), "wave": wave_to_json(wave),
                            "compare": wave_to_json(compare)})
        self._cache.set(f"beam:{session}", value, expire=BUS_EXPIRE_S)

    @staticmethod
    def read(cache, session: str):
        """(seq, wave, compare) of a session, or None if there is none or it is damaged."""
        try:
            d = json.loads(cache.get(f"beam:{session}"))
            return d["seq"], wave_from_json(d["wave"]), wave_from_json(d["compare"])
        except Exception:  # noqa: BLE001 - nothing, or a damaged entry: nothing to show
            return None


def ribbon(u, y, width: float):
    """Vertices (2N, 3) and faces (2N - 2, 3) of a ribbon along x with lateral deflection y."""
    n = len(u)
    top = np.column_stack([u, y, np.full(n, width / 2)])
    bottom = np.column_stack([u, y, np.full(n, -width / 2)])
    k = np.arange(n - 1)
    faces = np.concatenate([np.column_stack([k, k + 1, n + k]),
                            np.column_stack([k + 1, n + k + 1, n + k])])
    return np.vstack([top, bottom]).astype(np.float32), faces.astype(np.uint32)


def fin_plate(u, y, width: float, end):
    """Vertices (4, 3) and faces (2, 3) of the end body's plate at the free end, or None for the
    study's free end (0, 0, 0) or a fin of no span.

    Its span follows phi (docs/model.md section 8): phi = 1 - s_f^2 / (w^2 + h^2), so s_f =
    sqrt(1 - phi) sqrt(w^2 + h^2), drawn as sqrt(1 - phi) times the ribbon's width (the drawn
    beam has no thickness): phi = 0 as wide as the beam, phi < 0 wider, 0 < phi < 1 narrower and
    phi = 1 (a streamlined end) none.  Its chord is c_f / L = sqrt(3 j / mu), from the rule
    j = mu (c_f / L)^2 / 3 of a plate behind the end (design --fin-search's), kept in FIN_CHORD's
    range; it lies along the beam's tangent at u = 1."""
    mu, j, phi = (float(v) for v in end)
    if mu == j == phi == 0.0 or not phi < 1.0:
        return None
    span = width * np.sqrt(1.0 - phi)
    lo, hi, default = FIN_CHORD
    chord = float(np.clip(np.sqrt(3.0 * j / mu), lo, hi)) if mu > 0 and j > 0 else default
    x1, y1 = float(u[-1]), float(y[-1])
    slope = (y1 - float(y[-2])) / (x1 - float(u[-2]))
    dx, dy = np.array([1.0, slope]) / np.hypot(1.0, slope)
    x2, y2 = x1 + chord * dx, y1 + chord * dy
    verts = np.array([[x1, y1, span / 2], [x1, y1, -span / 2], [x2, y2, span / 2], [x2, y2, -span / 2]])
    return verts.astype(np.float32), np.array([[0, 2, 1], [1, 2, 3]], dtype=np.uint32)


def growth_per_cycle(omega: complex) -> float:
    """exp(-2 pi Im(omega) / Re(omega)): the factor |v| gains over one period (1 at a critical
    point, > 1 for a growing mode); NaN without a period (Re omega <= 0)."""
    omega = complex(omega)
    if not omega.real > 0 or not np.isfinite(omega.imag):
        return float("nan")
    return float(np.exp(-2 * np.pi * omega.imag / omega.real))


def deflection(wave: Wave | None, phase: float, amplitude: float, u) -> np.ndarray:
    """Re v(u, tau) = Re[f(u) e^{i omega tau}] at tau = phase / Re(omega) (phase in [0, 2 pi):
    one period), scaled so that max |v(u, 0)| = max |f| equals the display amplitude.

    The growth or decay e^{-Im(omega) tau} is included; without a period (Re omega <= 0) only
    Re[f e^{i phase}] is drawn.  Zero without a wave.  A Shape is drawn still (phase plays no
    part): amplitude v / peak.
    """
    if wave is None:
        return np.zeros(len(u))
    if isinstance(wave, Shape):
        ok = wave.peak > 0 and np.isfinite(wave.peak)
        return amplitude / wave.peak * np.interp(u, wave.u, wave.v) if ok else np.zeros(len(u))
    f = np.asarray(wave.f, dtype=complex)
    peak = float(np.max(np.abs(f))) if f.size else 0.0
    if not peak > 0 or not np.isfinite(peak):
        return np.zeros(len(u))
    omega = complex(wave.omega)
    envelope = np.exp(-omega.imag * phase / omega.real) if omega.real > 0 else 1.0
    v = (np.interp(u, wave.u, f.real) + 1j * np.interp(u, wave.u, f.imag)) * np.exp(1j * phase)
    return (amplitude / peak) * envelope * v.real


def frames(wave: Wave | None, n: int, amplitude: float, u) -> np.ndarray:
    """(n + 1, len(u)) deflections at tau = k T / n, k = 0..n, over one period T = 2 pi / Re omega
    (the last frame is tau = T: equal to the first times growth_per_cycle)."""
    return np.array([deflection(wave, 2 * np.pi * k / n, amplitude, u) for k in range(n + 1)])


def _growth_text(wave: Wave) -> str:
    g = growth_per_cycle(wave.omega)
    if not np.isfinite(g):
        return "growth per cycle: — (no period: Re ω ≤ 0)"
    what = ("neutral: a critical point" if abs(g - 1) < 1e-6 else "growing" if g > 1 else "decaying")
    return f"growth per cycle exp(−2π Im ω / Re ω) = **{g:.4g}** ({what})"


@dataclass
class _Gui:
    play: object
    speed: object
    phase: object
    amplitude: object
    aspect: object
    overlay: object
    info: object


@dataclass
class _View:
    client: object
    session: str | None
    gui: _Gui
    beam: object
    compare: object
    fin: object = None
    phase: float = 0.0
    playing: bool = True
    dirty: bool = True
    last_scrub: float = 0.0
    hold_until: float = 0.0  #: time.monotonic() until which the animation stands still (HOLD_S)


class BeamScenes:
    """The viser server and one scene per connected browser session."""

    U = np.linspace(0.0, 1.0, 121)

    def __init__(self, host: str = "127.0.0.1", port: int = 8080, fps: float = FPS):
        import viser
        self.fps = fps
        self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self.server.scene.set_up_direction("+z")
        # no shadow maps: every animation frame is drawn again, and in a browser without a GPU
        # (software WebGL shares the page's main thread) shadows made the 3D view take most of
        # the dashboard's main thread (bench/browser.py; README, Benchmarks)
        self.server.scene.configure_default_lights(cast_shadow=False)
        # no environment map either: in software WebGL, preparing viser's default one kept the
        # browser drawing for the first ~6 s of every 3D view (about 9 s of CPU on 2 cores, while
        # the dashboard draws its first figures); a hemisphere light gives the same look
        self.server.scene.configure_environment_map(None)
        self.server.scene.add_light_hemisphere("/light/sky", sky_color=(255, 255, 255),
                                               ground_color=(120, 120, 130), intensity=2.0)
        self._lock = threading.RLock()
        self._waves: OrderedDict[str, tuple[Wave | None, Wave | None]] = OrderedDict()
        self._views: dict[int, _View] = {}
        self._stop = threading.Event()
        self.server.on_client_connect(self._connect)
        self.server.on_client_disconnect(self._disconnect)
        self._thread = threading.Thread(target=self._animate, name="beam3d", daemon=True)
        self._thread.start()

    @property
    def port(self) -> int:
        return self.server.get_port()

    def stop(self):
        self._stop.set()
        self.server.stop()

    def follow(self, folder: str | Path) -> None:
        """Show what web workers put in a BeamBus at `folder` (polled every BUS_POLL_S)."""
        cache = open_cache(folder, 2 ** 27)
        seen: dict[str, int] = {}

        def poll():
            while not self._stop.wait(BUS_POLL_S):
                sessions = {s for s in self.viewers() if s}
                for gone in set(seen) - sessions:
                    del seen[gone]
                for session in sessions:
                    got = BeamBus.read(cache, session)
                    if got is not None and got[0] != seen.get(session):
                        seen[session] = got[0]
                        try:
                            self.show(session, got[1], got[2])
                        except Exception:  # noqa: BLE001 - one session's bad frame must not stop every view
                            log.exception("3D view: showing session %s's frame failed", session)

        threading.Thread(target=poll, name="beam3d-bus", daemon=True).start()

    # --- sessions ---------------------------------------------------------------
    def _session_of(self, client) -> str | None:
        """The session id in the websocket path /session/ID, or None."""
        try:  # viser keeps the live connection per client id; its request holds the path
            conn = self.server._websock_server._live_connections[client.client_id]
            path = conn.request.path
        except (AttributeError, KeyError):
            return None
        m = re.match(r"^/session/([0-9a-f]{32})/?(\?.*)?$", path or "")
        return m.group(1) if m else None

    def show(self, session: str, wave: Wave | Shape | None, compare: Wave | None = None) -> None:
        """Set what a session's viewers draw (only that session's)."""
        if not isinstance(session, str) or not SESSION_RE.match(session):
            return
        with self._lock:
            self._waves[session] = (wave, compare)
            self._waves.move_to_end(session)
            while len(self._waves) > MAX_SESSIONS:
                self._waves.popitem(last=False)
            views = [v for v in self._views.values() if v.session == session]
        for v in views:
            v.hold_until = time.monotonic() + HOLD_S
            self._refresh(v)

    def shown(self) -> dict:
        """{session: (label, compare label)} of what is shown (for tests and diagnostics)."""
        with self._lock:
            return {s: (w.label if w else None, c.label if c else None)
                    for s, (w, c) in self._waves.items()}

    def viewers(self) -> list[str | None]:
        with self._lock:
            return [v.session for v in self._views.values()]

    # --- per-client scene ------------------------------------------------------------
    def _connect(self, client) -> None:
        session = self._session_of(client)
        gui = client.gui
        gui.configure_theme(control_width="small", show_logo=False, show_share_button=False)
        # the panel as a caption along the bottom of the view, its controls folded: the beam is
        # drawn above it, uncovered, at the page's widths (the frame is a column of the page),
        # with the folder open as well as closed (CAMERA_*)
        gui.main_panel.float(x=-PANEL_GAP, y=-PANEL_GAP)
        info = gui.add_markdown("*waiting for a selection in the dashboard*")
        with gui.add_folder("animation and overlay", expand_by_default=False):
            play = gui.add_button("Pause")
            speed = gui.add_slider("cycles / s", min=0.05, max=2.0, step=0.05, initial_value=0.5)
            phase = gui.add_slider("phase Re(ω)τ (deg)", min=0, max=360, step=1, initial_value=0)
            amplitude = gui.add_slider("amplitude at τ = 0", min=0.0, max=0.5, step=0.01,
                                       initial_value=0.15)
            aspect = gui.add_slider("aspect w/L", min=0.02, max=0.5, step=0.01, initial_value=0.12)
            overlay = gui.add_checkbox("overlay comparison", initial_value=True)
        g = _Gui(play, speed, phase, amplitude, aspect, overlay, info)
        scene = client.scene
        verts, faces = ribbon(self.U, np.zeros_like(self.U), aspect.value)
        beam = scene.add_mesh_simple("/beam/surface", verts, faces, color=BEAM_COLOUR, side="double",
                                     cast_shadow=False, receive_shadow=False)
        compare = scene.add_mesh_simple("/beam/compare", verts, faces, color=COMPARE_COLOUR,
                                        side="double", opacity=0.55, visible=False,
                                        cast_shadow=False, receive_shadow=False)
        fin = scene.add_mesh_simple("/beam/fin", *fin_plate(self.U, np.zeros_like(self.U), aspect.value,
                                                            (0.0, 0.0, -1.0)),
                                    color=FIN_COLOUR, side="double", visible=False, cast_shadow=False,
                                    receive_shadow=False)
        scene.add_cylinder("/hinge", radius=0.025, height=0.5, color=(60, 60, 60))
        scene.add_box("/body", dimensions=(0.4, 0.1, 0.22), position=(-0.21, 0.0, 0.0),
                      color=(150, 150, 150))
        ys = np.array([-0.15, 0.0, 0.15])
        pts = np.array([[[-0.95, y, z], [-0.6, y, z]] for y in ys for z in (-0.08, 0.08)])
        scene.add_arrows("/flow/arrows", pts, (80, 160, 255), shaft_radius=0.008, head_radius=0.02,
                         head_length=0.05)
        for path, words, where in LABELS:  # above the beam and the panel, within the view's edges
            scene.add_label(path, words, position=where)
        scene.add_grid("/grid", width=3.0, height=1.5, position=(0.0, 0.0, -0.32))
        client.camera.position = CAMERA_POSITION
        client.camera.look_at = CAMERA_LOOK_AT
        view = _View(client, session, g, beam, compare, fin)

        @play.on_click
        def _(_event):
            view.playing = not view.playing
            play.label = "Pause" if view.playing else "Play"

        @phase.on_update
        def _(event):
            if event.client is not None:  # the user scrubbed: hold that phase
                view.playing = False
                play.label = "Play"
                view.phase = np.deg2rad(phase.value)
                view.dirty = True

        for h in (amplitude, aspect, overlay):
            h.on_update(lambda _e: setattr(view, "dirty", True))
        with self._lock:
            self._views[client.client_id] = view
        self._refresh(view)

    def _disconnect(self, client) -> None:
        with self._lock:
            self._views.pop(client.client_id, None)

    def _waves_of(self, view: _View):
        with self._lock:
            return self._waves.get(view.session, (None, None)) if view.session else (None, None)

    def _refresh(self, view: _View) -> None:
        wave, compare = self._waves_of(view)
        if view.session is None:
            text = "*this viewer is not attached to a dashboard session: open it from the dashboard*"
        elif wave is None:
            text = "*no eigenpair selected yet*"
        elif isinstance(wave, Shape):
            text = f"**shown:** {wave.label}"
        else:
            text = f"**shown:** {wave.label}\n\n{_growth_text(wave)}"
            text += (f"\n\n**comparison:** {compare.label}\n\n{_growth_text(compare)}" if compare
                     else "\n\n*no comparison pinned*")
        view.gui.info.content = text
        view.dirty = True
        self._draw(view)

    def _draw(self, view: _View) -> None:
        wave, compare = self._waves_of(view)
        g = view.gui
        amp, width = float(g.amplitude.value), float(g.aspect.value)
        y = deflection(wave, view.phase, amp, self.U)
        v, _ = ribbon(self.U, y, width)
        view.beam.vertices = v
        plate = fin_plate(self.U, y, width, wave.end) if wave is not None else None
        if plate is not None and view.fin is not None:
            view.fin.vertices = plate[0]
        if view.fin is not None:
            view.fin.visible = plate is not None
        show_cmp = compare is not None and bool(g.overlay.value)
        if show_cmp:
            vc, _ = ribbon(self.U, deflection(compare, view.phase, amp, self.U), width)
            view.compare.vertices = vc
        view.compare.visible = show_cmp
        view.dirty = False

    def _animate(self) -> None:
        last = time.monotonic()
        while not self._stop.wait(1.0 / self.fps):
            now = time.monotonic()
            dt, last = now - last, now
            with self._lock:
                views = list(self._views.values())
            for view in views:
                try:
                    still = isinstance(self._waves_of(view)[0], Shape)  # a frame of a transient
                    if view.playing and now >= view.hold_until and not still:
                        view.phase = (view.phase + 2 * np.pi * float(view.gui.speed.value) * dt) % (2 * np.pi)
                        if now - view.last_scrub > 0.25:
                            view.last_scrub = now
                            view.gui.phase.value = int(np.rad2deg(view.phase)) % 360
                        self._draw(view)
                    elif view.dirty:
                        self._draw(view)
                except Exception:  # a client that went away mid-frame
                    continue
