<?xml version="1.0" encoding="UTF-8"?>
<!-- mapalign over a LAN (scorers on other machines). Every process on every host uses this
     file: export CYCLONEDDS_URI=file:///path/to/lan.xml
     MAPALIGN_IFACE picks the network interface (default: Cyclone chooses one); discovery uses
     multicast plus the unicast peer MAPALIGN_PEER (default: localhost), so that networks
     without multicast work by naming the other host on each side. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="${MAPALIGN_IFACE:-}" autodetermine="${MAPALIGN_IFACE_AUTO:-true}"/>
      </Interfaces>
      <AllowMulticast>spdp</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
      <FragmentSize>64000B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
      <Peers><Peer address="${MAPALIGN_PEER:-127.0.0.1}"/></Peers>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize max="8MB"/>
      <Watermarks><WhcHigh>8MB</WhcHigh></Watermarks>
    </Internal>
  </Domain>
</CycloneDDS>
