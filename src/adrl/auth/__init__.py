"""Only the team: one key file per party (keys.py) and the tags of a run's messages (tags.py)."""

from .keys import (
    ENV,
    ORACLE,
    AuthError,
    PartyKeys,
    agent_party,
    existing_keys,
    folder_key,
    key_file_name,
    make_keys,
    parties,
    read_keys,
)
from .tags import (
    NONCE_LENGTH,
    TAG_LENGTH,
    answer_tag_problem,
    cost_tag,
    cost_tag_problem,
    registered_tag,
    registered_tag_problem,
    registration_tag,
    registration_tag_problem,
    session_key,
    sign_answer,
    sign_state,
    state_tag_problem,
)

__all__ = ["ENV", "NONCE_LENGTH", "ORACLE", "TAG_LENGTH", "AuthError", "PartyKeys", "agent_party",
           "answer_tag_problem", "cost_tag", "cost_tag_problem", "existing_keys", "folder_key", "key_file_name",
           "make_keys", "parties", "read_keys", "registered_tag", "registered_tag_problem", "registration_tag",
           "registration_tag_problem", "session_key", "sign_answer", "sign_state", "state_tag_problem"]
