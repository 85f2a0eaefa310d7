import os
import tempfile

# Keep the per-scenario throw-design cache inside the test session, so a
# fresh clone computes it for real and tests never see a stale file.
os.environ.setdefault("CATCHTHROW_CACHE", tempfile.mkdtemp(prefix="catchthrow-cache-"))
