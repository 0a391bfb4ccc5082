-- API tokens. A token is `glt_` + a public 8-character lookup prefix + 43 characters of secret (256
-- random bits, base64url); only the SHA-256 of the whole token is kept, so a stolen database holds
-- nothing that authenticates. `scope` is `read` or `write` (write includes read).
CREATE TABLE api_tokens (
    id            TEXT PRIMARY KEY,
    name          TEXT NOT NULL,
    prefix        TEXT NOT NULL UNIQUE,
    hash          TEXT NOT NULL,        -- lowercase hex SHA-256 of the token
    scope         TEXT NOT NULL,        -- read | write
    created_at    TEXT NOT NULL,
    last_used_at  TEXT,
    revoked_at    TEXT
);
