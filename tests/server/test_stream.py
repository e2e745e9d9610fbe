"""GET /v1/jobs/{id}:streamEvents: Server-Sent Events, replay, the end, the rate, the stream cap."""
import time

import helpers
from helpers import assert_error, busy_job, dno_job, quick_job


def read_all(s, job_id, last_event_id=None):
    st = s.stream(job_id, last_event_id=last_event_id)
    assert st.status == 200, (st.status, st.body())
    events = list(st.events(deadline_s=120))
    st.close()
    return st, events


def test_stream_events_in_order(server):
    """retry: 3000 first; state ... progress ... completed; ids increase; completed says SUCCEEDED."""
    s = server("--workers", "1")
    job_id = s.create(dno_job())["id"]
    st, events = read_all(s, job_id)
    assert st.lines[0] == b"retry: 3000\n" and st.retry == 3000
    assert st.headers["content-type"] == "text/event-stream"
    assert st.headers["cache-control"] == "no-cache"
    kinds = [e["event"] for e in events]
    assert kinds[0] == "state" and kinds[-1] == "completed" and kinds.count("completed") == 1
    assert set(kinds) <= {"state", "progress", "log", "completed"}
    assert "progress" in kinds
    ids = [e["id"] for e in events]
    assert all(b > a for a, b in zip(ids, ids[1:])), ids
    done = events[-1]["json"]
    assert done["state"] == "SUCCEEDED" and done["id"] == job_id and done["result"]["samples"]
    for e in events:
        if e["event"] == "progress":
            p = e["json"]
            assert p["name"] == "jobs/" + job_id and p["state"] in ("RUNNING", "CANCELLING")
            assert 0 <= p["done"] <= p["total"] and 0 <= p["fraction"] <= 1
            assert p["phase"] in ("phase0", "phase1", "phase2", "phase3", "single", "guidance")
    _, replay = read_all(s, job_id, last_event_id=0)  # every event from the first
    progress = [e["json"] for e in replay if e["event"] == "progress"]
    fractions = [p["fraction"] for p in progress]
    assert fractions == sorted(fractions) and abs(fractions[-1] - 1) < 1e-9, fractions
    # The work weighs the steps: the 8 plain-sampling steps of phase 0 are less than their share of steps.
    first_dno = next(p for p in progress if p["phase"] != "phase0" and p["done"] < p["total"])
    assert first_dno["fraction"] < first_dno["done"] / first_dno["total"], first_dno


def test_warnings_are_logged_as_the_job_starts(server):
    """Each of the result's warnings is a log event (WARNING) after RUNNING and before the first progress."""
    s = server("--workers", "1")
    job_id = s.create(dno_job(prompt="please lift the zorblax mug"))["id"]
    _, events = read_all(s, job_id, last_event_id=0)
    kinds = [e["event"] for e in events]
    logs = [e for e in events if e["event"] == "log"]
    running = next(i for i, e in enumerate(events) if e["event"] == "state" and e["json"]["state"] == "RUNNING")
    assert logs and running < kinds.index("log") < kinds.index("progress"), kinds
    for e in logs:
        assert e["json"]["name"] == "jobs/" + job_id and e["json"]["seq"] == e["id"]
        assert e["json"]["severity"] == "WARNING"
    warnings = events[-1]["json"]["result"]["warnings"]
    assert [e["json"]["message"] for e in logs] == warnings
    assert any("zorblax" in w for w in warnings), warnings


def test_full_history_and_replay(server):
    """Last-Event-ID: 0 replays everything (QUEUED, RUNNING, progress, completed); a later id replays only what follows."""
    s = server("--workers", "1")
    job_id = s.create(dno_job())["id"]
    s.wait(job_id)
    _, events = read_all(s, job_id, last_event_id=0)
    ids = [e["id"] for e in events]
    assert ids == list(range(1, len(events) + 1)), ids
    assert events[0]["event"] == "state" and events[0]["json"]["state"] == "QUEUED"
    assert events[1]["event"] == "state" and events[1]["json"]["state"] == "RUNNING"
    assert events[-1]["event"] == "completed" and events[-1]["json"]["state"] == "SUCCEEDED"
    phases = [e["json"]["phase"] for e in events if e["event"] == "progress"]
    assert phases[0] == "phase0" and "phase1" in phases and "phase2" in phases
    assert phases == sorted(phases, key=["phase0", "phase1", "phase2", "phase3"].index)  # in pipeline order

    middle = ids[len(ids) // 2]
    _, later = read_all(s, job_id, last_event_id=middle)
    assert [e["id"] for e in later] == [i for i in ids if i > middle]
    assert [e["data"] for e in later] == [e["data"] for e in events if e["id"] > middle]


def test_finished_stream_gives_204(server):
    """After completed, Last-Event-ID >= the completed id -> 204; without it -> a completed snapshot."""
    s = server()
    job_id = s.create(quick_job())["id"]
    _, events = read_all(s, job_id)
    last = events[-1]["id"]
    for lei in (last, last + 5):
        st = s.stream(job_id, last_event_id=lei)
        assert st.status == 204 and st.body() == b""
        st.close()
    st, again = read_all(s, job_id)
    assert [e["event"] for e in again] == ["completed"] and again[0]["id"] == last
    st2, earlier = read_all(s, job_id, last_event_id=last - 1)
    assert [e["id"] for e in earlier] == [last]
    # A garbage Last-Event-ID is ignored (a fresh snapshot).
    _, fresh = read_all(s, job_id, last_event_id="abc")
    assert [e["event"] for e in fresh] == ["completed"]


def test_progress_at_most_five_per_second(server):
    """Progress events of one phase are >= 0.2 s apart (the job's own elapsedSeconds) and fewer than its steps."""
    s = server("--workers", "1")
    job_id = s.create(dno_job(steps=(3, 3)))["id"]
    s.wait(job_id)
    _, events = read_all(s, job_id, last_event_id=0)
    progress = [e["json"] for e in events if e["event"] == "progress"]
    total = progress[-1]["total"]
    assert progress[-1]["done"] == total
    if helpers.TIME_SCALE == 1:  # phase 0's quick steps were thinned out (under TSan no step is that quick)
        assert len(progress) < total, (len(progress), total)
    for a, b in zip(progress, progress[1:]):
        if a["phase"] == b["phase"] and b["done"] != b["total"]:
            gap = b["elapsedSeconds"] - a["elapsedSeconds"]
            assert gap >= 0.195, (gap, a, b)
    span = progress[-1]["elapsedSeconds"] - progress[0]["elapsedSeconds"]
    phases = len({p["phase"] for p in progress})
    assert len(progress) <= 5 * span + phases + 1, (len(progress), span)


def test_stream_of_cancelled_job_ends(server):
    """A stream of a RUNNING job that is cancelled shows CANCELLING, then completed with CANCELLED."""
    s = server("--workers", "1")
    job_id = s.create(busy_job())["id"]
    s.wait_state(job_id, "RUNNING")
    st = s.stream(job_id)
    events = []
    for e in st.events(deadline_s=60):
        events.append(e)
        if len(events) == 1:
            s.cancel(job_id)
    st.close()
    assert events[-1]["event"] == "completed" and events[-1]["json"]["state"] == "CANCELLED"
    assert any(e["event"] == "state" and e["json"]["state"] == "CANCELLING" for e in events)
    assert events[-1]["json"]["error"]["code"] == 1


def test_stream_cap(server):
    """--max-streams 2: two open streams on a queued job, the third (and a :wait) -> 429 TOO_MANY_STREAMS; /healthz stays fast."""
    s = server("--workers", "1", "--max-streams", "2", "--http-threads", "8")
    busy = s.create(busy_job())["id"]
    queued = s.create(quick_job())["id"]
    open_streams = [s.stream(queued) for _ in range(2)]
    for st in open_streams:
        assert st.status == 200
        assert st.response.readline() == b"retry: 3000\n"
    third = s.get(f"/v1/jobs/{queued}:streamEvents", timeout=5)
    err = assert_error(third, 429, "TOO_MANY_STREAMS")
    assert int(third.headers["Retry-After"]) >= 1
    assert any(d["@type"].endswith("RetryInfo") for d in err["details"])
    assert_error(s.get(f"/v1/jobs/{queued}:wait", params={"timeout": "1s"}), 429, "TOO_MANY_STREAMS")
    worst = 0.0
    for _ in range(20):
        t0 = time.monotonic()
        assert s.get("/healthz", timeout=2).status_code == 200
        worst = max(worst, time.monotonic() - t0)
    assert worst < 0.5, worst
    assert s.get("/v1/info", timeout=2).status_code == 200
    assert s.get("/metrics", timeout=2).status_code == 200
    for st in open_streams:
        st.close()
    # The slots come back once the server notices the clients left (within about a second).
    deadline = time.monotonic() + 10
    while True:
        r = s.get(f"/v1/jobs/{queued}:wait", params={"timeout": "0s"})
        if r.status_code == 200:
            break
        assert time.monotonic() < deadline, "stream slots never freed"
        time.sleep(0.1)
    assert "\nhoidini_sse_streams 0\n" in s.metrics_text()
    s.cancel(queued)
    s.cancel(busy)


def test_heartbeat_comment(server):
    """With --heartbeat 0.3 a stream of a waiting job gets ': ping' comments."""
    s = server("--workers", "1", "--heartbeat", "0.3")
    busy = s.create(busy_job())["id"]
    queued = s.create(quick_job())["id"]
    st = s.stream(queued, timeout=10)
    t0 = time.monotonic()
    lines = []
    while b": ping\n" not in lines and len(lines) < 20:
        lines.append(st.response.readline())
    waited = time.monotonic() - t0
    st.close()
    assert b": ping\n" in lines, lines
    assert 0.25 < waited < 5, waited
    s.cancel(queued)
    s.cancel(busy)
