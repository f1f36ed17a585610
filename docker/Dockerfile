# srmyade in a container: Debian 12 + Debian's YADE + the package (same steps as scripts/install.sh).
#   docker build -f docker/Dockerfile -t srmyade .
#   docker run --rm -v "$PWD/out:/out" srmyade demo --out /out
#   docker run --rm -v "$PWD/data:/data" -v "$PWD/out:/out" srmyade pipeline /data/config.yaml --out /out
FROM debian:bookworm
ENV DEBIAN_FRONTEND=noninteractive SRMYADE_VENV=/opt/srmyade-venv MPLBACKEND=Agg
COPY . /src/srmyade
# install.sh also installs python3-mpi4py + openmpi-bin (srmyade run dst --mpi N); the container runs as root:
ENV OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
RUN bash /src/srmyade/scripts/install.sh "" && rm -rf /var/lib/apt/lists/* /root/.cache
ENV PATH=/opt/srmyade-venv/bin:$PATH
WORKDIR /out
ENTRYPOINT ["srmyade"]
CMD ["--help"]
