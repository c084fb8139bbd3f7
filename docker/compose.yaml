# docker compose -f docker/compose.yaml up --build   then open http://127.0.0.1:8080/
services:
  haptic-server:
    image: haptic-impedance-lab:1.0.0   # also the image of docker/k8s/sweep-job.yaml
    build:
      context: ..
      dockerfile: docker/Dockerfile
    ports:
      - "127.0.0.1:8080:8080"   # loopback only on the host
    environment:
      - TZ=UTC
    # Optional real-time scheduling for the loop thread (the server carries on without it):
    cap_add:
      - SYS_NICE
    ulimits:
      rtprio: 99
      memlock: -1
    volumes:
      - recordings:/app/recordings   # flushed on SIGTERM (docker compose stop)
    stop_grace_period: 20s
    restart: unless-stopped
volumes:
  recordings:
