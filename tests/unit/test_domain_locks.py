"""The domain locks (binform_sim.run.domains): a domain's namespace holds one run at a
time, two namespaces share a domain, a free domain is one nobody holds in any namespace,
and a lock file that outlived its run holds nothing."""

from __future__ import annotations

from pathlib import Path

import pytest

from binform_sim.run import domains


def claim(domain: int | None = None, namespace: str = "/") -> int:
    """Claim and release at once: the domain it was given, or RuntimeError."""
    with domains.claimed_domain(domain, namespace) as claimed:
        return claimed


@pytest.fixture(autouse=True)
def lock_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setattr(domains, "DOMAIN_LOCKS", tmp_path)
    return tmp_path


def test_one_namespace_of_a_domain_holds_one_run() -> None:
    refused = pytest.raises(RuntimeError, match="ROS_DOMAIN_ID 7 is in use in namespace /team_a")
    with domains.claimed_domain(7, "/team_a"), refused:
        claim(7, "team_a")
    assert claim(7, "/team_a") == 7  # released: free again


def test_two_namespaces_and_the_root_share_a_domain() -> None:
    with (
        domains.claimed_domain(7, "/team_a"),
        domains.claimed_domain(7, "/lab/team_b"),
        domains.claimed_domain(7) as root,
    ):
        assert root == 7
        assert domains.holder(7, "/lab/team_b") is not None
        with pytest.raises(RuntimeError, match="ROS_DOMAIN_ID 7 is in use by another"):
            claim(7)


def test_a_free_domain_is_held_by_nobody_in_any_namespace(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(domains, "AUTO_DOMAINS", range(1, 3))
    with domains.claimed_domain(1, "/team_a"):
        assert [claim() for _ in range(5)] == [2] * 5  # random order: never 1
        with domains.claimed_domain(2), pytest.raises(RuntimeError, match="no free"):
            claim()


def test_a_lock_file_that_outlived_its_run_holds_nothing(lock_dir: Path) -> None:
    with domains.claimed_domain(7, "/team_a"):
        assert domains.holder(7, "/team_a") is not None
    assert (lock_dir / "7@team_a.lock").is_file()  # left behind, holding the pid
    assert domains.holder(7, "/team_a") is None
    assert not domains.held_in_any_namespace(7)
    assert domains.lock_file(7, "/lab/team_b").name == "7@lab.team_b.lock"
