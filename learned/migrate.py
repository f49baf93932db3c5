"""Files written before there were domains, read today: the one place a record without a domain is given one."""
from __future__ import annotations

from typing import Any, Mapping

from tamp.registry import DEFAULT_DOMAIN


def recorded_domain(record: Mapping[str, Any] | None) -> str:
    """The domain a dataset manifest (or the "dataset" section of a weights' config.json) names. Those written
    before there were domains name none; they were all made in the first domain, tamp.registry.DEFAULT_DOMAIN,
    and are migrated to it here (the only place the learned code falls back to a domain)."""
    return (record or {}).get("domain", DEFAULT_DOMAIN)
