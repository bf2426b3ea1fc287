<?xml version="1.0" encoding="UTF-8"?>
<!-- mapalign over a LAN (scorers on other machines). Every process on every host uses this
     file: export CYCLONEDDS_URI=file:///path/to/lan.xml (README "Scorers on other machines").
     One environment variable per setting, each optional, read by every mapalign process:
       MAPALIGN_IFACE=eth0          the network interface (default: Cyclone picks one)
       MAPALIGN_PEERS=hostA,hostB   unicast discovery peers, for networks without multicast
     The two are added by the processes themselves (wire/src/dds.cpp), as a configuration
     fragment after this file: an XML file cannot turn one variable into a list of peers.
     Discovery uses multicast and, always, this host's loopback (so that processes on the same
     host find each other when multicast is blocked). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <AllowMulticast>spdp</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
      <FragmentSize>64000B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
      <Peers><Peer address="127.0.0.1"/></Peers>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize max="8MB"/>
      <!-- WhcHighInit too: Cyclone starts a writer's limit of unacknowledged bytes at 30 kB and
           adapts it; a reader that died without a goodbye acknowledges nothing until its lease
           ends (10 s), so a writer past 30 kB blocked that long (a coordinator killed early in a
           job stalled the hypothesizer's next withdrawal: jobs 9 s late). -->
      <Watermarks><WhcHigh>8MB</WhcHigh><WhcHighInit>8MB</WhcHighInit></Watermarks>
      <!-- Samples whose serialized (CDR) size is beyond this are dropped with a warning as soon
           as their first fragment arrives, before reassembly or deserialization (issue 11): a
           rogue writer cannot make a node allocate GBs. Well above the largest real sample
           (a 50 M pixel map is 50 MB); Cyclone's default is 2 GiB. -->
      <MaxSampleSize>256MiB</MaxSampleSize>
    </Internal>
  </Domain>
</CycloneDDS>
