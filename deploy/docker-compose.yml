# pdr-server with its data on a named volume. From the repository root:
#   podman-compose -f deploy/docker-compose.yml up -d --build      (or: docker compose -f ...)
# Add the TLS proxy (https:// and wss://) with a second file:
#   podman-compose -f deploy/docker-compose.yml -f deploy/docker-compose.tls.yml up -d --build
# Every pdr-server option is an environment variable (docs/deployment.md, "Configuration").
services:
  pdr:
    build:
      context: ..
      dockerfile: deploy/Dockerfile
    image: ${PDR_IMAGE:-localhost/pdr-server:latest}
    restart: unless-stopped
    environment:
      # No value: taken from the shell when set (podman-compose 1.0.3 leaves ${VAR:-} unexpanded).
      PDR_TOKEN:
      PDR_THREADS: ${PDR_THREADS:-2}
    volumes:
      - pdr-data:/var/lib/pdr
    ports:
      - "${PDR_BIND:-127.0.0.1}:${PDR_HTTP_PORT:-8080}:8080"
    stop_grace_period: 15s

volumes:
  pdr-data: {}
