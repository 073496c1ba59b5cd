"""One job per client and channel: a new one cancels the one it supersedes."""

import pytest

from wallchaos.explore.jobs import Jobs, check_client
from wallchaos.model.params import ParameterError


def test_a_new_job_cancels_the_previous_of_its_client_and_channel():
    jobs = Jobs()
    a = jobs.start("c1", "diagram")
    other_client = jobs.start("c2", "diagram")
    other_channel = jobs.start("c1", "run")
    b = jobs.start("c1", "diagram")
    assert a.cancelled and not b.cancelled
    assert not other_client.cancelled and not other_channel.cancelled
    jobs.finish(a)  # a finished, superseded job does not unregister its successor
    assert jobs.live() == 3
    for j in (b, other_client, other_channel):
        jobs.finish(j)
    assert jobs.live() == 0


def test_finished_diagrams_are_kept_per_client_and_bounded():
    jobs = Jobs(keep_diagrams=2)
    for c in ("a", "b", "c"):
        jobs.keep_diagram(c, "key", c.upper())
    assert jobs.diagram("a", "key") is None
    assert jobs.diagram("c", "key") == "C" and jobs.diagram("c", "other") is None


def test_client_ids():
    assert check_client(None, "1.2.3.4") == "1.2.3.4"
    assert check_client("ab-9_Z", "x") == "ab-9_Z"
    with pytest.raises(ParameterError, match="client must be"):
        check_client("../etc", "x")
