"""learned.migrate: a dataset manifest or weights config written before there were domains."""
from learned.migrate import recorded_domain
from tamp.registry import DEFAULT_DOMAIN


def test_a_record_without_a_domain_is_of_the_first_domain_and_one_with_a_domain_keeps_it():
    assert recorded_domain({"label_vocabulary": ["none"]}) == DEFAULT_DOMAIN
    assert recorded_domain(None) == recorded_domain({}) == DEFAULT_DOMAIN
    assert recorded_domain({"domain": "navigate"}) == "navigate"
