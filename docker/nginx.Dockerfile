# The load balancer of docker/compose.yaml: Debian 12's nginx (1.22, the version the scale-out
# test runs), configured by docker/nginx.conf, which compose mounts at /etc/nginx/nginx.conf
# (built from debian:12 rather than the official nginx:1.22 image, which is Debian 11 based).
FROM debian:12-slim
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends nginx curl \
 && rm -rf /var/lib/apt/lists/* \
 && ln -sf /dev/stdout /var/log/nginx/access.log \
 && ln -sf /dev/stderr /var/log/nginx/error.log
# The master runs as root, as in the official nginx image (its workers run unprivileged): as a
# non-root user, opening the configuration's access_log /dev/stdout can fail with EACCES when the
# container's stdout belongs to root (seen with nginx -t as www-data on this machine).
EXPOSE 8080
# SIGQUIT: nginx's graceful stop (finishes the requests it is proxying).
STOPSIGNAL SIGQUIT
ENTRYPOINT ["nginx", "-g", "daemon off;"]
